// kinema_generation end to end, as a separate process over real sockets: a client sends start,
// append and stop; frames arrive with consecutive sequence numbers, 30 fps timestamps, the
// segment switching at the append and the end flag; two streams stay independent; bad commands
// are rejected while a stream runs; the status heartbeat carries the counters and lists each topic
// once, and clean streams drop nothing; every frame's pos is the forward kinematics of its
// rotations; SIGTERM stops it.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <zmq.hpp>

#include "model/random_model.h"
#include "msgs/curve_keys.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/smpl_frame.h"
#include "msgs/smpl_kinematics.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"
#include "tests/support/generation_node_command.h"

namespace kinema::model {
namespace {

using namespace std::chrono_literals;

class GenerationNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/kinema-generation-node-" + std::to_string(::getpid());
    std::filesystem::create_directories(dir_);
    ModelConfig c;
    c.name = "node-test";
    c.tae.width = 32;
    c.transformer.layers = 2;
    c.transformer.heads = 4;
    c.transformer.embed_dim = 64;
    c.transformer.mlp_hidden = 128;
    c.head.width = 64;
    c.head.blocks = 2;
    c.diffusion.train_steps = c.diffusion.sampling_steps = 10;
    c.sampling.end_threshold = 0;
    RandomModelOptions options;
    options.prompts = {"walk", "wave", "a person stands still"};
    options.feature_std = 0.001f;
    model_ = WriteRandomModel(c, dir_ + "/model", options);
    pub_ = "ipc://" + dir_ + "/pub";
    cmd_ = "ipc://" + dir_ + "/cmd";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<testing::ChildProcess> StartNode(const std::vector<std::string>& extra = {}) {
    return std::make_unique<testing::ChildProcess>(
        testing::GenerationNodeCommand(KINEMA_GENERATION_BIN, model_, pub_, cmd_, extra));
  }

  // Sends a command, retrying while the node starts; the reply.
  msgs::CommandReply Send(msgs::CommandClient& client, const msgs::MotionCommand& command) {
    return Send(client, msgs::Encode(command));
  }
  msgs::CommandReply Send(msgs::CommandClient& client, const std::string& bytes) {
    for (int attempt = 0; attempt < 100; ++attempt) {
      if (auto reply = client.Request(bytes, 200ms)) return msgs::DecodeCommandReply(*reply);
    }
    ADD_FAILURE() << "no reply from the node";
    return {};
  }

  std::string dir_, model_, pub_, cmd_;
  zmq::context_t context_{1};
};

msgs::MotionCommand Command(const std::string& stream, msgs::CommandAction action,
                            const std::string& text = "", std::optional<uint64_t> seed = {}) {
  msgs::MotionCommand c;
  c.stream = stream;
  c.action = action;
  c.text = text;
  c.seed = seed;
  return c;
}

// Every frame's pos is the neutral skeleton posed by its root_pos, root_rot and rot: joint 0 at
// root_pos, each bone at its rest length.
void ExpectForwardKinematics(const msgs::SmplFrame& f) {
  EXPECT_EQ(f.joint_positions,
            msgs::SmplForwardKinematics(f.root_translation, f.root_orientation, f.local_rotations))
      << "frame " << f.frame;
  for (int k = 0; k < 3; ++k) EXPECT_EQ(f.joint_positions[k], f.root_translation[k]);
  for (int j = 1; j < msgs::kSmplJointCount; ++j) {
    const int parent = msgs::kSmplParents[j];
    double bone = 0.0, rest = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double d = f.joint_positions[3 * j + k] - f.joint_positions[3 * parent + k];
      bone += d * d;
      rest += msgs::kSmplRestOffsets[j][k] * msgs::kSmplRestOffsets[j][k];
    }
    EXPECT_NEAR(std::sqrt(bone), std::sqrt(rest), 1e-5)
        << "frame " << f.frame << " " << msgs::kSmplJointNames[j];
  }
}

TEST_F(GenerationNodeTest, StartAppendStopOverRealSockets) {
  auto node = StartNode();
  msgs::Subscriber frames(context_, {{pub_}, {"motion/smpl", "generation/status"}});
  msgs::CommandClient client(context_, cmd_);
  // A heartbeat first: then the subscription is in place and no frame can be missed.
  std::optional<msgs::ReceivedMessage> first;
  for (int i = 0; i < 300 && !first; ++i) first = frames.Receive(100ms);
  ASSERT_TRUE(first) << "no status from the node: " << node->stderr_text();
  ASSERT_TRUE(Send(client, Command("a", msgs::CommandAction::kStart, "walk", 1)).accepted);
  ASSERT_TRUE(Send(client, Command("b", msgs::CommandAction::kStart, "wave", 2)).accepted);

  std::map<std::string, std::vector<msgs::SmplFrame>> got;
  std::vector<msgs::NodeStatus> statuses;
  bool appended = false, stopped_a = false, rejected_checked = false;
  uint64_t last_seq = 0;
  bool have_seq = false;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline &&
         (got["a"].empty() || !got["a"].back().end_of_stream || statuses.size() < 2)) {
    auto message = frames.Receive(100ms);
    if (!message) continue;
    if (message->topic == "generation/status") {
      statuses.push_back(msgs::DecodeNodeStatus(message->body));
      continue;
    }
    const msgs::SmplFrame f = msgs::DecodeSmplFrame(message->body);
    if (have_seq) {
      EXPECT_EQ(f.seq, last_seq + 1) << "the publisher's sequence has no gaps";
    }
    last_seq = f.seq;
    have_seq = true;
    got[f.stream].push_back(f);
    const size_t n = got["a"].size();
    if (!appended && n >= 24) {
      ASSERT_TRUE(Send(client, Command("a", msgs::CommandAction::kAppend, "wave")).accepted);
      appended = true;
    }
    if (!rejected_checked && n >= 30) {
      // Bad commands while "a" runs: each gets a reason; "a" continues.
      EXPECT_NE(Send(client, Command("zz", msgs::CommandAction::kStop)).reason.find("no such"),
                std::string::npos);
      EXPECT_NE(Send(client, Command("c", msgs::CommandAction::kStart, "backflip", 1))
                    .reason.find("'backflip'"),
                std::string::npos);
      EXPECT_NE(Send(client, std::string("\xc1")).reason.find("malformed"), std::string::npos);
      rejected_checked = true;
    }
    if (!stopped_a && appended && got["a"].back().segment == 1 && n >= 60) {
      ASSERT_TRUE(Send(client, Command("a", msgs::CommandAction::kStop)).accepted);
      stopped_a = true;
    }
  }
  const auto& a = got["a"];
  ASSERT_FALSE(a.empty());
  ASSERT_TRUE(a.back().end_of_stream) << "stream a never ended";
  std::set<uint32_t> segments;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].frame, i);
    EXPECT_EQ(a[i].end_of_stream, i + 1 == a.size());
    if (i > 0) {
      EXPECT_GE(a[i].segment, a[i - 1].segment);
      // Real-time pacing: nominal times 1/30 s apart, unless an underrun re-anchored them.
      const int64_t dt = a[i].t_wall_ns - a[i - 1].t_wall_ns;
      EXPECT_GE(dt, 1e9 / 30 - 2) << "frame " << i;
    }
    segments.insert(a[i].segment);
  }
  EXPECT_EQ(segments, (std::set<uint32_t>{0, 1}));
  const auto& b = got["b"];
  ASSERT_GE(b.size(), 30u) << "stream b ran alongside";
  for (size_t i = 0; i < b.size(); ++i) EXPECT_EQ(b[i].frame, i);
  EXPECT_FALSE(b.back().end_of_stream) << "stopping a does not stop b";
  EXPECT_EQ(b.back().segment, 0u);

  ASSERT_GE(statuses.size(), 2u);
  const msgs::NodeStatus& status = statuses.back();
  EXPECT_EQ(status.node, "generation");
  EXPECT_EQ(status.counters.extra.count("underruns"), 1u);
  EXPECT_GE(status.counters.extra.at("streams_started"), 2u);
  EXPECT_GE(status.counters.decode_errors, 1u);
  EXPECT_GE(status.counters.extra.at("commands_rejected"), 3u);
  // The malformed command is the only message lost; the frames of "a" generated ahead of its
  // stop are discarded, not dropped.
  EXPECT_EQ(status.counters.dropped, status.counters.decode_errors);
  EXPECT_EQ(status.topics, (std::vector<std::string>{"motion/smpl", "generation/status"}));
  for (const auto& [stream, list] : got) {
    for (const msgs::SmplFrame& f : list) ExpectForwardKinematics(f);
  }

  node->Signal(SIGTERM);
  EXPECT_EQ(node->Wait(10s), 0) << node->stderr_text();
}

TEST_F(GenerationNodeTest, CleanStreamsDropNothingAndTheStatusListsEachTopicOnce) {
  auto node = StartNode({"--set", "generation.on_motion_end=end"});
  msgs::Subscriber sub(context_, {{pub_}, {"motion/smpl", "generation/status"}});
  msgs::CommandClient client(context_, cmd_);
  std::optional<msgs::ReceivedMessage> first;
  for (int i = 0; i < 300 && !first; ++i) first = sub.Receive(100ms);
  ASSERT_TRUE(first) << "no status from the node: " << node->stderr_text();
  // "ends" runs out its one second of motion; "stopped" is stopped by its client while the node
  // holds frames generated ahead of it (discarded: no loss).
  msgs::MotionCommand ends = Command("ends", msgs::CommandAction::kStart, "walk", 3);
  ends.max_duration = 1.0f;
  ASSERT_TRUE(Send(client, ends).accepted);
  ASSERT_TRUE(Send(client, Command("stopped", msgs::CommandAction::kStart, "wave", 4)).accepted);

  std::map<std::string, std::vector<msgs::SmplFrame>> got;
  std::optional<msgs::NodeStatus> after;  // a status once both streams are over
  bool stop_sent = false;
  const auto over = [&](const std::string& stream) {
    return !got[stream].empty() && got[stream].back().end_of_stream;
  };
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline && !after) {
    auto message = sub.Receive(100ms);
    if (!message) continue;
    if (message->topic == "generation/status") {
      msgs::NodeStatus status = msgs::DecodeNodeStatus(message->body);
      if (over("ends") && over("stopped") && status.counters.extra.at("streams_active") == 0) {
        after = std::move(status);
      }
      continue;
    }
    const msgs::SmplFrame f = msgs::DecodeSmplFrame(message->body);
    got[f.stream].push_back(f);
    if (!stop_sent && got["stopped"].size() >= 20) {
      ASSERT_TRUE(Send(client, Command("stopped", msgs::CommandAction::kStop)).accepted);
      stop_sent = true;
    }
  }
  ASSERT_TRUE(after) << "the streams did not end: " << node->stderr_text();
  size_t frames = 0;
  for (const auto& [stream, list] : got) {
    for (size_t i = 0; i < list.size(); ++i) {
      EXPECT_EQ(list[i].frame, i) << stream;
      ExpectForwardKinematics(list[i]);
    }
    frames += list.size();
  }
  EXPECT_GE(got["ends"].size(), 30u) << "at least one second at 30 fps";
  const msgs::NodeStatus& status = *after;
  EXPECT_EQ(status.topics, (std::vector<std::string>{"motion/smpl", "generation/status"}));
  EXPECT_EQ(status.counters.dropped, 0u);
  EXPECT_EQ(status.counters.decode_errors, 0u);
  EXPECT_EQ(status.counters.published, frames) << "every frame sent, no heartbeat counted";
  EXPECT_EQ(status.counters.extra.at("frames_published"), frames);
  EXPECT_GT(status.counters.extra.at("frames_discarded"), 0u) << "the stop discarded look-ahead";
  EXPECT_EQ(status.counters.extra.at("streams_failed"), 0u);

  node->Signal(SIGTERM);
  EXPECT_EQ(node->Wait(10s), 0) << node->stderr_text();
}

TEST_F(GenerationNodeTest, BadSetupIsAClearErrorAndExitStatus) {
  {
    testing::ChildProcess node({KINEMA_GENERATION_BIN, "--model", dir_ + "/missing.yaml"});
    EXPECT_EQ(node.Wait(20s), 1);
    EXPECT_NE(node.stderr_text().find("no model config at"), std::string::npos)
        << node.stderr_text();
  }
  {
    auto node = StartNode({"--set", "generation.pacing=fast"});
    EXPECT_EQ(node->Wait(20s), 2);
    EXPECT_NE(node->stderr_text().find("pacing 'fast'"), std::string::npos) << node->stderr_text();
  }
  {
    auto node = StartNode({"--set", "generation.buffer_frame=3"});
    EXPECT_EQ(node->Wait(20s), 2);
    EXPECT_NE(node->stderr_text().find("buffer_frame"), std::string::npos) << node->stderr_text();
  }
  {
    auto node = StartNode({"--set", "generation.max_batch=0"});
    EXPECT_EQ(node->Wait(20s), 2);
    EXPECT_NE(node->stderr_text().find("max_batch must be >= 1"), std::string::npos)
        << node->stderr_text();
  }
  {
    auto node = StartNode({"--set", "generation.idle_prompt=dance"});
    EXPECT_EQ(node->Wait(20s), 1);
    EXPECT_NE(node->stderr_text().find("idle prompt"), std::string::npos) << node->stderr_text();
  }
  {
    auto node = StartNode({"--set", "generation.unknown_prompts=maybe"});
    EXPECT_EQ(node->Wait(20s), 2);
    EXPECT_NE(node->stderr_text().find("generation.unknown_prompts: expected reject or accept, "
                                       "found \"maybe\""),
              std::string::npos)
        << node->stderr_text();
  }
}

// With a security section the node's sockets are CURVE servers: a client with a listed key is
// answered and receives the status; a plaintext client and one with an unlisted key get nothing,
// and the node counts the unlisted key as a refused peer. A non-loopback tcp bind in plaintext is
// refused.
TEST_F(GenerationNodeTest, CurveKeysAdmitOnlyListedClients) {
  const msgs::CurveKeyPair node_keys = msgs::GenerateCurveKeyPair();
  const msgs::CurveKeyPair client_keys = msgs::GenerateCurveKeyPair();
  const msgs::CurveKeyPair stranger_keys = msgs::GenerateCurveKeyPair();
  msgs::WriteCurveKeyFiles(node_keys, dir_, "generation", false);
  msgs::WriteCurveKeyFiles(client_keys, dir_, "client", false);
  auto node = StartNode({"--set", "security.key=" + dir_ + "/generation.key", "--set",
                         "security.clients=[" + dir_ + "/client.pub]"});
  msgs::SubscriberOptions options{{pub_}, {"generation/status"}};
  options.curve[pub_] = {node_keys.public_key, client_keys};
  msgs::Subscriber status(context_, options);
  std::optional<msgs::ReceivedMessage> first;
  for (int i = 0; i < 300 && !first; ++i) first = status.Receive(100ms);
  ASSERT_TRUE(first) << "no status over CURVE: " << node->stderr_text();

  // The listed client is answered.
  msgs::CommandClient listed(context_, cmd_, msgs::CurveClient{node_keys.public_key, client_keys});
  const auto reply = listed.Request(msgs::Encode(Command("a", msgs::CommandAction::kStop)), 5s);
  ASSERT_TRUE(reply) << node->stderr_text();
  EXPECT_NE(msgs::DecodeCommandReply(*reply).reason.find("no such stream"), std::string::npos);
  // A plaintext client and an unlisted key get no reply.
  msgs::CommandClient plaintext(context_, cmd_);
  EXPECT_FALSE(plaintext.Request(msgs::Encode(Command("a", msgs::CommandAction::kStop)), 1s));
  msgs::CommandClient stranger(context_, cmd_,
                               msgs::CurveClient{node_keys.public_key, stranger_keys});
  EXPECT_FALSE(stranger.Request(msgs::Encode(Command("a", msgs::CommandAction::kStop)), 1s));
  uint64_t refused = 0;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (refused < 1 && std::chrono::steady_clock::now() < deadline) {
    if (auto message = status.Receive(100ms)) {
      refused = msgs::DecodeNodeStatus(message->body).counters.extra.at("peers_refused");
    }
  }
  // (ZeroMQ drops the plaintext client at the mechanism mismatch, before ZAP sees it.)
  EXPECT_EQ(refused, 1u) << "the unlisted key";
  node->Signal(SIGTERM);
  EXPECT_EQ(node->Wait(10s), 0) << node->stderr_text();

  // A network address in plaintext is refused before anything binds; with a key it is not this
  // check that stops it.
  auto remote = StartNode(
      {"--set", "node.allow_remote=true", "--set", "node.pub_endpoint=tcp://192.0.2.1:7000"});
  EXPECT_NE(remote->Wait(20s), 0);
  EXPECT_NE(remote->stderr_text().find("tcp://192.0.2.1:7000\" is reachable from the network "
                                       "and would be plaintext"),
            std::string::npos)
      << remote->stderr_text();
  EXPECT_NE(remote->stderr_text().find("security.allow_insecure"), std::string::npos);
}

TEST(GenerationVocabularyTest, TheShippedModelPrintsItsWordsSynonymsAndStopWords) {
  testing::ChildProcess node({KINEMA_GENERATION_BIN, "--vocabulary"});
  ASSERT_EQ(node.Wait(60s), 0) << node.stderr_text();
  const std::string& out = node.stdout_text();
  EXPECT_NE(out.find("words of the training captions"), std::string::npos) << out;
  EXPECT_NE(out.find(" walks "), std::string::npos) << out;
  EXPECT_NE(out.find("synonyms"), std::string::npos) << out;
  EXPECT_NE(out.find("  leap -> jumps\n"), std::string::npos) << out;
  EXPECT_NE(out.find("words left out as naming no motion"), std::string::npos) << out;
}

}  // namespace
}  // namespace kinema::model
