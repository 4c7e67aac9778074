// RetargetNode's message handling in-process (inproc sockets): modes, stream capacity and
// timeouts, rejected frames, mid-stream joins; and the batch inputs (a .kbag recording).
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <msgpack.hpp>
#include <thread>

#include "msgs/recording.h"
#include "retarget/batch.h"
#include "retarget/node/retarget_node.h"
#include "tests/retarget/fixtures.h"

namespace kinema::retarget {
namespace {

using std::chrono::milliseconds;

std::shared_ptr<spdlog::logger> QuietLogger() {
  return std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
}

// An encoded frame with its joint positions ("pos") replaced by `positions`: what a foreign or
// broken publisher could send (Encode itself cannot make a wrong count or a NaN).
std::string WithPositions(const std::string& bytes, const std::vector<float>& positions) {
  const msgpack::object_handle h = msgpack::unpack(bytes.data(), bytes.size());
  const msgpack::object_map& map = h.get().via.map;
  msgpack::sbuffer out;
  msgpack::packer<msgpack::sbuffer> p(out);
  p.pack_map(map.size);
  for (uint32_t i = 0; i < map.size; ++i) {
    p.pack(map.ptr[i].key);
    if (map.ptr[i].key.as<std::string>() == "pos") {
      p.pack(positions);
    } else {
      p.pack(map.ptr[i].val);
    }
  }
  return std::string(out.data(), out.size());
}

class NodeLogicTest : public ::testing::Test {
 protected:
  NodeLogicTest()
      // The node's stream semantics frame by frame: the balance filter, which holds frames, has
      // its own test below.
      : model_(testing::LoadRobot("kinema", {"balance.enabled=false"})),
        publisher_(context_, {"inproc://node_logic"}),
        subscriber_(context_, {{"inproc://node_logic"}, {std::string(msgs::kRobotFrameTopic)}}) {
    publisher_.WaitForSubscribers(msgs::kRobotFrameTopic, 1, std::chrono::seconds(5));
  }

  msgs::ReceivedMessage Message(const std::string& stream, uint64_t frame, uint64_t seq,
                                bool eos = false) {
    msgs::SmplFrame f = testing::ClipFrames()[frame % 600];
    f.stream = stream;
    f.frame = frame;
    f.seq = seq;
    f.end_of_stream = eos;
    return {std::string(msgs::kSmplFrameTopic), msgs::Encode(f), 0};
  }

  std::vector<msgs::RobotFrame> Published() {
    std::vector<msgs::RobotFrame> frames;
    while (std::optional<msgs::ReceivedMessage> m = subscriber_.Receive(milliseconds(50))) {
      frames.push_back(msgs::DecodeRobotFrame(m->body));
    }
    return frames;
  }

  RetargetModel model_;
  zmq::context_t context_;
  msgs::Publisher publisher_;
  msgs::Subscriber subscriber_;
};

TEST_F(NodeLogicTest, ReliableModeRetargetsEveryFrameOfEveryStream) {
  RetargetNode node(model_, {}, QuietLogger());
  uint64_t seq = 0;
  for (uint64_t i = 0; i < 10; ++i) {
    node.Handle(Message("a", i, seq++), publisher_);
    node.Handle(Message("b", i, seq++, i == 9), publisher_);
  }
  EXPECT_EQ(node.active_streams(), 1u);  // "b" ended
  const std::vector<msgs::RobotFrame> frames = Published();
  ASSERT_EQ(frames.size(), 20u);
  for (size_t k = 0; k < frames.size(); ++k) EXPECT_EQ(frames[k].seq, k);  // one topic counter
  EXPECT_EQ(frames[1].stream, "b");
  EXPECT_EQ(frames[1].source_seq, 1u);
  EXPECT_EQ(node.health().counters.dropped, 0u);
  EXPECT_EQ(node.gaps(), 0u);
}

TEST_F(NodeLogicTest, WithBalanceHeldFramesGoOutAtTheEndOfTheStreamAndWhenItTimesOut) {
  const RetargetModel balanced = testing::LoadRobot("kinema");
  const uint64_t preview = static_cast<uint64_t>(balanced.mapping().balance.preview_frames);
  ASSERT_TRUE(balanced.mapping().balance.enabled);
  RetargetNodeConfig config;
  config.stream_timeout_s = 0.05;
  RetargetNode node(balanced, config, QuietLogger());
  uint64_t seq = 0;
  for (uint64_t i = 0; i < 10; ++i) node.Handle(Message("ends", i, seq++, i == 9), publisher_);
  for (uint64_t i = 0; i < 10; ++i) node.Handle(Message("idles", i, seq++), publisher_);
  std::vector<msgs::RobotFrame> frames = Published();
  // "ends": all 10 (its end flushed the held ones); "idles": all but the held ones.
  ASSERT_EQ(frames.size(), 10u + 10u - preview);
  std::this_thread::sleep_for(milliseconds(80));
  node.ExpireStreams(std::chrono::steady_clock::now(), publisher_);
  EXPECT_EQ(node.active_streams(), 0u);
  // The held frames, then the end the source never sent: the last pose one frame later.
  const std::vector<msgs::RobotFrame> late = Published();
  ASSERT_EQ(late.size(), preview + 1);
  EXPECT_TRUE(late.back().end_of_stream);
  EXPECT_EQ(late.back().end_reason.rfind("producer lost: no frames for", 0), 0u)
      << late.back().end_reason;
  EXPECT_EQ(late.back().joint_positions, late[late.size() - 2].joint_positions);
  frames.insert(frames.end(), late.begin(), late.end());
  std::map<std::string, std::vector<uint64_t>> order;
  for (size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].seq, k);
    order[frames[k].stream].push_back(frames[k].frame);
  }
  ASSERT_EQ(order["ends"].size(), 10u);
  ASSERT_EQ(order["idles"].size(), 11u);
  for (const auto& [stream, indices] : order) {
    for (uint64_t i = 0; i < indices.size(); ++i) EXPECT_EQ(indices[i], i) << stream;
  }
  EXPECT_TRUE(frames[9].end_of_stream);
  EXPECT_EQ(frames[9].end_reason, "");
  EXPECT_EQ(node.health().counters.extra.at("streams_ended_here"), 1u);
  EXPECT_EQ(node.health().counters.dropped, 0u);
  // A node that stops publishes what it holds.
  for (uint64_t i = 0; i < 10; ++i) node.Handle(Message("stops", i, seq++), publisher_);
  EXPECT_EQ(Published().size(), 10u - preview);
  node.FlushStreams(publisher_);
  EXPECT_EQ(Published().size(), preview);
}

TEST_F(NodeLogicTest, LatestModeKeepsTheNewestFrameOfEachStreamAndEveryEnd) {
  RetargetNodeConfig config;
  config.latest_only = true;
  RetargetNode node(model_, config, QuietLogger());
  uint64_t seq = 0;
  for (uint64_t i = 0; i < 5; ++i) node.Handle(Message("a", i, seq++), publisher_);
  node.Handle(Message("b", 0, seq++, true), publisher_);
  node.Handle(Message("b", 0, seq++), publisher_);  // a new stream "b" after its end
  node.Flush(publisher_);
  const std::vector<msgs::RobotFrame> frames = Published();
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].stream, "b");  // the end of stream, never skipped
  EXPECT_TRUE(frames[0].end_of_stream);
  EXPECT_EQ(frames[1].stream, "a");
  EXPECT_EQ(frames[1].frame, 4u);  // only the newest of a's five
  // Skipped by design: counted as superseded, not dropped.
  EXPECT_EQ(node.health().counters.extra.at("frames_superseded"), 4u);
  EXPECT_EQ(node.health().counters.dropped, 0u);
  EXPECT_EQ(node.gaps(), 0u);  // superseded frames are not gaps
}

TEST_F(NodeLogicTest, CapacityTimeoutsRejectionsAndJoinsAreCountedNotFatal) {
  RetargetNodeConfig config;
  config.max_streams = 2;
  config.stream_timeout_s = 0.05;
  RetargetNode node(model_, config, QuietLogger());
  uint64_t seq = 0;
  node.Handle(Message("a", 0, seq++), publisher_);
  node.Handle(Message("b", 7, seq++), publisher_);  // joins at frame 7
  node.Handle(Message("c", 0, seq++), publisher_);  // over capacity
  EXPECT_EQ(node.health().counters.dropped, 1u);
  EXPECT_NE(node.health().last_errors.at("streams").find("\"c\""), std::string::npos);
  EXPECT_NE(node.health().last_errors.at("stream").find("joined at frame 7"), std::string::npos);
  // A frame the decoder accepts but Retarget rejects.
  msgs::SmplFrame far = testing::ClipFrames()[1];
  far.stream = "a";
  far.frame = 1;
  far.seq = seq++;
  far.joint_positions[4] = 5e4f;
  node.Handle({std::string(msgs::kSmplFrameTopic), msgs::Encode(far), 0}, publisher_);
  EXPECT_EQ(node.health().counters.dropped, 2u);
  EXPECT_NE(node.health().last_errors.at("invalid").find("beyond 1e4 m"), std::string::npos);
  // Garbage, a message of another topic, a frame for another version: counted or ignored.
  node.Handle({std::string(msgs::kSmplFrameTopic), "\xc1", 0}, publisher_);
  node.Handle({"motion/other", "whatever", 0}, publisher_);
  EXPECT_EQ(node.health().counters.decode_errors, 1u);
  EXPECT_EQ(node.health().counters.received, 6u);
  // Idle streams time out, freeing capacity.
  std::this_thread::sleep_for(milliseconds(80));
  node.ExpireStreams(std::chrono::steady_clock::now(), publisher_);
  EXPECT_EQ(node.active_streams(), 0u);
  node.Handle(Message("c", 0, seq++), publisher_);
  EXPECT_EQ(node.active_streams(), 1u);
  // a:0, b:7, their ends made at the timeout (a:1, b:8), c:0.
  const std::vector<msgs::RobotFrame> frames = Published();
  ASSERT_EQ(frames.size(), 5u);
  std::map<std::string, uint64_t> ends;
  for (const msgs::RobotFrame& f : frames) {
    if (f.end_of_stream) ends[f.stream] = f.frame;
  }
  EXPECT_EQ(ends, (std::map<std::string, uint64_t>{{"a", 1}, {"b", 8}}));
}

TEST_F(NodeLogicTest, FrameZeroAgainEndsTheOldStreamFirst) {
  RetargetNode node(model_, {}, QuietLogger(), 99);
  uint64_t seq = 0;
  for (uint64_t i = 0; i < 3; ++i) node.Handle(Message("a", i, seq++), publisher_);
  // The producer restarted (a new incarnation) and started "a" again.
  msgs::SmplFrame again = testing::ClipFrames()[0];
  again.stream = "a";
  again.seq = 0;
  again.incarnation = 1234;
  node.Handle({std::string(msgs::kSmplFrameTopic), msgs::Encode(again), 0}, publisher_);
  const std::vector<msgs::RobotFrame> frames = Published();
  ASSERT_EQ(frames.size(), 5u);  // 0 1 2, the old stream's end (3), the new stream's 0
  EXPECT_TRUE(frames[3].end_of_stream);
  EXPECT_EQ(frames[3].frame, 3u);
  EXPECT_EQ(frames[3].end_reason, "producer lost: it restarted");
  EXPECT_FALSE(frames[4].end_of_stream);
  EXPECT_EQ(frames[4].frame, 0u);
  for (const msgs::RobotFrame& f : frames) EXPECT_EQ(f.incarnation, 99u);
  EXPECT_EQ(node.active_streams(), 1u);
}

TEST_F(NodeLogicTest, NaNFramesAndWrongJointCountsAreCountedAndDropped) {
  RetargetNode node(model_, {}, QuietLogger());
  node.Handle(Message("a", 0, 0), publisher_);
  const std::string good = Message("a", 1, 1).body;
  std::vector<float> nan_positions(3 * msgs::kSmplJointCount, 0.5f);
  nan_positions[7] = std::nanf("");
  node.Handle({std::string(msgs::kSmplFrameTopic), WithPositions(good, nan_positions), 0},
              publisher_);
  node.Handle({std::string(msgs::kSmplFrameTopic),
               WithPositions(good, std::vector<float>(3 * 24, 0.0f)), 0},  // SMPL's 24 joints
              publisher_);
  EXPECT_EQ(node.health().counters.decode_errors, 2u);
  EXPECT_NE(node.health().last_errors.at("decode").find("expected an array of 66 numbers"),
            std::string::npos)
      << node.health().last_errors.at("decode");
  node.Handle(Message("a", 1, 2), publisher_);  // the stream goes on
  const std::vector<msgs::RobotFrame> frames = Published();
  ASSERT_EQ(frames.size(), 2u);
  for (const msgs::RobotFrame& f : frames) {
    for (size_t j = 0; j < f.joint_positions.size(); ++j) {
      EXPECT_TRUE(std::isfinite(f.joint_positions[j]));
      EXPECT_GE(f.joint_positions[j], model_.robot().joints()[j].lower - 1e-6);
      EXPECT_LE(f.joint_positions[j], model_.robot().joints()[j].upper + 1e-6);
    }
  }
}

TEST_F(NodeLogicTest, FramesThePublisherSkippedAreAGap) {
  RetargetNode node(model_, {}, QuietLogger());
  uint64_t seq = 0;
  for (uint64_t i = 0; i < 5; ++i) node.Handle(Message("a", i, seq++), publisher_);
  node.Handle(Message("a", 9, seq++), publisher_);  // seq continuous, frames 5..8 never sent
  EXPECT_EQ(node.gaps(), 1u);
  EXPECT_EQ(node.health().counters.dropped, 4u);
  EXPECT_NE(node.health().last_errors.at("gap").find("frames 5..8 missing"), std::string::npos);
  node.Handle(Message("a", 12, seq + 3), publisher_);  // lost on the wire: one gap, 3 messages
  EXPECT_EQ(node.gaps(), 2u);
  EXPECT_EQ(node.health().counters.dropped, 7u);
}

TEST(BatchInputTest, ARecordingOfMotionSmplRetargetsLikeTheFrames) {
  const std::string path = ::testing::TempDir() + "/retarget_input.kbag";
  const std::vector<msgs::SmplFrame>& clip = testing::ClipFrames();
  {
    msgs::RecordingWriter writer(path);
    for (int i = 0; i < 30; ++i) {
      writer.Write({std::string(msgs::kSmplFrameTopic), msgs::Encode(clip[i]), 0, 0});
      if (i == 10) writer.Write({"retarget/status", "not a frame", 0, 0});
    }
  }
  const model::MotionInput input = model::LoadMotion(path);
  ASSERT_EQ(input.frames.size(), 30u);
  EXPECT_EQ(input.skipped_records, 1);
  const RetargetModel model = testing::LoadRobot("kinema");
  const std::vector<msgs::SmplFrame> direct(clip.begin(), clip.begin() + 30);
  const BatchResult a = RetargetMotion(model, input.frames, input.fps, false);
  const BatchResult b = RetargetMotion(model, direct, 30.0, false);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].joint_positions, b.frames[i].joint_positions) << i;
  }
  std::remove(path.c_str());
  EXPECT_THROW(model::LoadMotion("motion.bvh"), std::invalid_argument);
}

}  // namespace
}  // namespace kinema::retarget
