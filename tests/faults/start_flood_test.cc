// A flood of starts against a real kinema_generation (a small random-weight model, real-time
// pacing): 200 starts sent as fast as four REQ sockets allow. What must not be lost: a reply to
// every request, each refusal saying why (capacity), the real time of the streams that were
// admitted (no more than the node says it can serve), and exactly one end-of-stream frame per
// stream, at stop and at the node's shutdown.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/smpl_frame.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"
#include "tests/support/generation_node_command.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kStarts = 200;
constexpr int kSockets = 4;

class StartFloodTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/kinema-start-flood-" + std::to_string(::getpid());
    std::filesystem::create_directories(dir_);
    testing::ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", dir_ + "/model"});
    ASSERT_EQ(writer.Wait(60s), 0) << writer.stderr_text();
    pub_ = "ipc://" + dir_ + "/pub";
    cmd_ = "ipc://" + dir_ + "/cmd";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The node, and its first "running" status (it calibrates before it reports running): the
  // subscription is then in place and no frame can be missed.
  std::unique_ptr<testing::ChildProcess> StartNode(msgs::Subscriber& subscriber,
                                                   msgs::NodeStatus* status,
                                                   const std::vector<std::string>& extra = {}) {
    auto node = std::make_unique<testing::ChildProcess>(testing::GenerationNodeCommand(
        KINEMA_GENERATION_BIN, dir_ + "/model/model.yaml", pub_, cmd_, extra));
    const auto deadline = Clock::now() + 60s;
    while (Clock::now() < deadline) {
      const std::optional<msgs::ReceivedMessage> m = subscriber.Receive(100ms);
      if (m && m->topic == "generation/status") {
        *status = msgs::DecodeNodeStatus(m->body);
        if (status->state == msgs::NodeState::kRunning) return node;
      }
    }
    ADD_FAILURE() << "no running status from the node: " << node->stderr_text();
    return node;
  }

  // Floods the node started with `extra` options (and this max_streams); checks every reply,
  // the admitted streams' real time and their ends.
  void Flood(int max_streams, std::vector<std::string> extra);

  msgs::Subscriber Subscribe() {
    msgs::SubscriberOptions options{{pub_}, {"motion/smpl", "generation/status"}};
    options.receive_hwm = 100000;  // nothing lost to this reader
    return msgs::Subscriber(context_, options);
  }

  std::string dir_, pub_, cmd_;
  zmq::context_t context_{1};
};

msgs::MotionCommand Command(const std::string& stream, msgs::CommandAction action) {
  msgs::MotionCommand c;
  c.stream = stream;
  c.action = action;
  if (action == msgs::CommandAction::kStart) {
    c.text = "a person walks forward";
    c.seed = 1;
  }
  return c;
}

// What a start's reply says of the node's capacity: "capacity N streams ..., K running" when
// accepted, "at capacity: N streams ..., K running" when refused.
struct Load {
  int capacity = -1;
  int running = -1;
};
Load ParseLoad(const std::string& reason) {
  static const std::regex pattern(R"(capacity:? (\d+) streams?[^,]*, (?:[^,]*, )?(\d+) running)");
  std::smatch m;
  if (!std::regex_search(reason, m, pattern)) return {};
  return {std::stoi(m[1]), std::stoi(m[2])};
}

void StartFloodTest::Flood(int max_streams, std::vector<std::string> extra) {
  extra.insert(extra.end(), {"--set", "generation.max_streams=" + std::to_string(max_streams)});
  msgs::Subscriber subscriber = Subscribe();
  msgs::NodeStatus status;
  auto node = StartNode(subscriber, &status, extra);
  ASSERT_EQ(status.counters.extra.count("capacity"), 1u);
  const uint64_t reported_capacity = status.counters.extra.at("capacity");
  ASSERT_GE(reported_capacity, 1u);
  ASSERT_LE(reported_capacity, static_cast<uint64_t>(max_streams));

  // 200 starts of distinct streams, from four sockets at once, each as fast as replies come.
  std::vector<std::optional<msgs::CommandReply>> replies(kStarts);
  std::vector<std::thread> senders;
  for (int t = 0; t < kSockets; ++t) {
    senders.emplace_back([&, t] {
      msgs::CommandClient client(context_, cmd_);
      for (int i = t; i < kStarts; i += kSockets) {
        const std::string id = "flood" + std::to_string(i);
        if (auto reply =
                client.Request(msgs::Encode(Command(id, msgs::CommandAction::kStart)), 10s)) {
          replies[i] = msgs::DecodeCommandReply(*reply);
        }
      }
    });
  }
  for (std::thread& t : senders) t.join();

  std::vector<std::string> admitted;
  int largest_capacity = static_cast<int>(reported_capacity);
  for (int i = 0; i < kStarts; ++i) {
    ASSERT_TRUE(replies[i]) << "start " << i << " got no reply";
    const msgs::CommandReply& r = *replies[i];
    EXPECT_EQ(r.stream, "flood" + std::to_string(i));
    const Load load = ParseLoad(r.reason);
    if (r.accepted) {
      admitted.push_back(r.stream);
      ASSERT_GE(load.capacity, 1) << "an accepted start's reason gives the capacity: " << r.reason;
      EXPECT_LE(load.running, load.capacity) << r.reason;
      largest_capacity = std::max(largest_capacity, load.capacity);
    } else {
      EXPECT_TRUE(r.reason.find("capacity") != std::string::npos ||
                  r.reason.find("max_streams") != std::string::npos)
          << r.reason;
      EXPECT_GE(load.capacity, 1) << "a refusal gives the capacity and the load: " << r.reason;
    }
  }
  ASSERT_GE(admitted.size(), 1u);
  EXPECT_LE(admitted.size(), static_cast<size_t>(largest_capacity));
  EXPECT_LE(admitted.size(), static_cast<size_t>(max_streams));

  // The admitted streams run in real time: over 4 s, 30 frames a second by their nominal times
  // (an underrun re-anchors the schedule later, lowering this rate).
  std::map<std::string, std::vector<msgs::SmplFrame>> frames;
  std::optional<msgs::NodeStatus> last_status;
  const auto receive_for = [&](Clock::duration how_long, const auto& done) {
    const auto end = Clock::now() + how_long;
    while (Clock::now() < end && !done()) {
      const std::optional<msgs::ReceivedMessage> m = subscriber.Receive(50ms);
      if (!m) continue;
      if (m->topic == "generation/status") {
        last_status = msgs::DecodeNodeStatus(m->body);
      } else {
        const msgs::SmplFrame f = msgs::DecodeSmplFrame(m->body);
        frames[f.stream].push_back(f);
      }
    }
  };
  receive_for(4s, [] { return false; });
  for (const std::string& id : admitted) {
    const auto& f = frames[id];
    ASSERT_GE(f.size(), 60u) << id << " delivered too few frames";
    const double seconds = (f.back().t_wall_ns - f.front().t_wall_ns) / 1e9;
    const double fps = (f.size() - 1) / seconds;
    EXPECT_GE(fps, 27.0) << id << ": " << f.size() << " frames over " << seconds << " s";
    for (size_t i = 0; i < f.size(); ++i) ASSERT_EQ(f[i].frame, i) << id;
  }
  for (const auto& [id, f] : frames) {
    EXPECT_NE(std::find(admitted.begin(), admitted.end(), id), admitted.end())
        << "frames of a refused stream: " << id;
  }
  ASSERT_TRUE(last_status);
  EXPECT_EQ(last_status->counters.extra.at("streams_refused_capacity"),
            static_cast<uint64_t>(kStarts) - admitted.size());
  EXPECT_EQ(last_status->counters.extra.at("streams_active"), admitted.size());

  // Each admitted stream's stop yields exactly one end-of-stream frame, its last.
  msgs::CommandClient client(context_, cmd_);
  for (const std::string& id : admitted) {
    const auto reply = client.Request(msgs::Encode(Command(id, msgs::CommandAction::kStop)), 10s);
    ASSERT_TRUE(reply);
    EXPECT_TRUE(msgs::DecodeCommandReply(*reply).accepted) << id;
  }
  const auto all_ended = [&] {
    for (const std::string& id : admitted) {
      if (frames[id].empty() || !frames[id].back().end_of_stream) return false;
    }
    return true;
  };
  receive_for(10s, all_ended);
  receive_for(500ms, [] { return false; });  // anything that would come after the end
  for (const std::string& id : admitted) {
    const auto& f = frames[id];
    ASSERT_FALSE(f.empty());
    EXPECT_TRUE(f.back().end_of_stream) << id << " never ended";
    EXPECT_EQ(std::count_if(f.begin(), f.end(), [](const auto& x) { return x.end_of_stream; }), 1)
        << id;
    for (size_t i = 0; i < f.size(); ++i) ASSERT_EQ(f[i].frame, i) << id;
  }

  node->Signal(SIGTERM);
  EXPECT_EQ(node->Wait(20s), 0) << node->stderr_text();
  EXPECT_NE(node->stderr_text().find("capacity: "), std::string::npos) << "the start-up log";
}

// The default settings: the small model serves its 8 streams (max_streams) in real time on most
// machines, so max_streams is what refuses the rest.
TEST_F(StartFloodTest, AFloodOfStartsAdmitsWhatRunsInRealTimeAndRefusesTheRestSayingWhy) {
  Flood(8, {});
}

// One stream a round and 5 % of a latent's 133 ms for all of them (7 ms): the small model's
// capacity in real time is a few streams, far below max_streams, and it is what refuses the rest.
TEST_F(StartFloodTest, AFloodOfStartsStopsAtTheRealTimeCapacity) {
  Flood(64, {"--set", "generation.max_batch=1", "--set", "generation.capacity_margin=0.05"});
}

TEST_F(StartFloodTest, AtShutdownEveryRunningStreamGetsItsEndOfStreamFrame) {
  msgs::Subscriber subscriber = Subscribe();
  msgs::NodeStatus status;
  auto node = StartNode(subscriber, &status);
  msgs::CommandClient client(context_, cmd_);
  const auto reply = client.Request(msgs::Encode(Command("a", msgs::CommandAction::kStart)), 10s);
  ASSERT_TRUE(reply);
  ASSERT_TRUE(msgs::DecodeCommandReply(*reply).accepted);
  std::vector<msgs::SmplFrame> frames;
  const auto deadline = Clock::now() + 30s;
  bool signalled = false;
  while (Clock::now() < deadline && (frames.empty() || !frames.back().end_of_stream)) {
    const std::optional<msgs::ReceivedMessage> m = subscriber.Receive(50ms);
    if (!m || m->topic != "motion/smpl") continue;
    frames.push_back(msgs::DecodeSmplFrame(m->body));
    if (!signalled && frames.size() >= 10) {
      node->Signal(SIGTERM);  // while the stream runs
      signalled = true;
    }
  }
  ASSERT_TRUE(signalled);
  ASSERT_FALSE(frames.empty());
  EXPECT_TRUE(frames.back().end_of_stream) << "the stream ended without its end frame";
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].frame, i);
    EXPECT_EQ(frames[i].end_of_stream, i + 1 == frames.size()) << i;
  }
  EXPECT_EQ(node->Wait(20s), 0) << node->stderr_text();
}

}  // namespace
}  // namespace kinema
