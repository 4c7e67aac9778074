// kinema_retarget run as a process over real sockets: the latched description, one robot frame
// per input frame for several streams, a sequence gap counted in the status, a garbage message
// counted while the node keeps serving, a clean exit on SIGTERM.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <thread>

#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/topics.h"
#include "msgs/transport.h"
#include "tests/retarget/fixtures.h"
#include "tests/support/child_process.h"

namespace kinema::retarget {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

struct Received {
  std::vector<msgs::RobotDescription> descriptions;
  std::map<std::string, std::vector<msgs::RobotFrame>> frames;  // by stream
  std::vector<msgs::NodeStatus> statuses;
};

// Reads everything the node publishes for up to `timeout`, until `done` says so.
template <typename Done>
void Collect(msgs::Subscriber& sub, Received* r, milliseconds timeout, Done done) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline && !done()) {
    std::optional<msgs::ReceivedMessage> m = sub.Receive(milliseconds(20));
    if (!m) continue;
    if (m->topic == msgs::kRobotDescriptionTopic) {
      r->descriptions.push_back(msgs::DecodeRobotDescription(m->body));
    } else if (m->topic == msgs::kRobotFrameTopic) {
      msgs::RobotFrame f = msgs::DecodeRobotFrame(m->body);
      r->frames[f.stream].push_back(f);
    } else if (m->topic == msgs::StatusTopic("retarget")) {
      r->statuses.push_back(msgs::DecodeNodeStatus(m->body));
    }
  }
}

TEST(RetargetNodeTest, ServesStreamsCountsGapsAndGarbageAndStopsCleanly) {
  zmq::context_t context;
  msgs::Publisher generation(context, {"tcp://127.0.0.1:*"});
  const std::string node_pub =
      "ipc:///tmp/kinema_retarget_test_" + std::to_string(getpid()) + "/retarget.pub";
  kinema::testing::ChildProcess node({KINEMA_RETARGET_BIN, "--log-level", "warn", "--set",
                                      "node.input_endpoints=[" + generation.endpoint() + "]",
                                      "--set", "node.pub_endpoint=" + node_pub, "--set",
                                      "node.heartbeat_period_s=0.2", "run"});
  msgs::Subscriber sub(context, {{node_pub}, {}});
  Received r;
  // Start-up by handshake: the node subscribes to us; we receive its latched description.
  ASSERT_TRUE(generation.WaitForSubscribers(msgs::kSmplFrameTopic, 1, seconds(20)))
      << node.stderr_text();
  Collect(sub, &r, seconds(10), [&] { return !r.descriptions.empty(); });
  ASSERT_FALSE(r.descriptions.empty()) << node.stderr_text();
  const msgs::RobotDescription& description = r.descriptions.front();
  EXPECT_EQ(description.robot, "kinema_humanoid");
  EXPECT_EQ(description.joint_names.size(), 21u);

  // Two interleaved streams of 40 frames; the publisher loses seq 30..34 (a gap of 5 messages)
  // and a garbage message arrives on motion/smpl.
  const std::vector<msgs::SmplFrame>& clip = testing::ClipFrames();
  uint64_t seq = 0;
  int sent = 0;
  for (int i = 0; i < 40; ++i) {
    for (const std::string stream : {"alpha", "beta"}) {
      msgs::SmplFrame f = clip[i];
      f.stream = stream;
      f.frame = i;
      f.seq = seq++;
      f.end_of_stream = stream == "beta" && i == 39;
      if (f.seq >= 30 && f.seq < 35) continue;  // lost on the way
      generation.Publish(msgs::kSmplFrameTopic, msgs::Encode(f));
      ++sent;
      generation.ProcessSubscriptions();
      std::this_thread::sleep_for(milliseconds(1));  // pacing at 1 kHz, not synchronisation
    }
    if (i == 20) generation.Publish(msgs::kSmplFrameTopic, std::string("\x81\xa4type\xa3xyz", 10));
  }
  const auto frames = [&] { return r.frames["alpha"].size() + r.frames["beta"].size(); };
  Collect(sub, &r, seconds(20), [&] { return frames() >= static_cast<size_t>(sent); });
  ASSERT_EQ(frames(), static_cast<size_t>(sent)) << node.stderr_text();
  for (const auto& [stream, list] : r.frames) {
    for (size_t k = 1; k < list.size(); ++k) {
      EXPECT_GT(list[k].frame, list[k - 1].frame) << stream;  // in order
      EXPECT_EQ(list[k].model_hash, description.model_hash);
      EXPECT_EQ(list[k].joint_positions.size(), 21u);
    }
  }
  EXPECT_TRUE(r.frames["beta"].back().end_of_stream);
  EXPECT_EQ(r.frames["alpha"].back().frame, 39u);

  // The status shows the gap and the garbage; the node keeps serving.
  const auto counted = [&] {
    return !r.statuses.empty() && r.statuses.back().counters.decode_errors >= 1 &&
           r.statuses.back().counters.dropped >= 6;
  };
  Collect(sub, &r, seconds(10), counted);
  ASSERT_TRUE(counted()) << node.stderr_text();
  const msgs::NodeStatus& status = r.statuses.back();
  EXPECT_EQ(status.state, msgs::NodeState::kRunning);
  EXPECT_EQ(status.counters.decode_errors, 1u);
  EXPECT_EQ(status.counters.dropped, 6u);  // the 5 lost messages and the garbage one
  EXPECT_EQ(status.counters.extra.at("frames_superseded"), 0u);  // reliable mode skips nothing
  EXPECT_EQ(status.topics,
            (std::vector<std::string>{"robot/description", "robot/frame", "retarget/status"}));
  ASSERT_TRUE(status.last_errors.count("gap"));
  EXPECT_NE(status.last_errors.at("gap").find("5 messages lost"), std::string::npos)
      << status.last_errors.at("gap");
  EXPECT_TRUE(status.last_errors.count("decode"));
  msgs::SmplFrame more = clip[40];
  more.stream = "alpha";
  more.frame = 40;
  more.seq = seq++;
  generation.Publish(msgs::kSmplFrameTopic, msgs::Encode(more));
  Collect(sub, &r, seconds(10), [&] { return r.frames["alpha"].back().frame == 40; });
  EXPECT_EQ(r.frames["alpha"].back().frame, 40u);
  // The description is re-sent periodically.
  Collect(sub, &r, seconds(5), [&] { return r.descriptions.size() >= 2; });
  EXPECT_GE(r.descriptions.size(), 2u);

  node.Signal(SIGTERM);
  EXPECT_EQ(node.Wait(seconds(10)), 0) << node.stderr_text();
}

TEST(RetargetNodeTest, AConfigNamingAMissingBodyFailsAtStartUpNamingIt) {
  kinema::testing::ChildProcess node(
      {KINEMA_RETARGET_BIN, "--set", "targets.head.body=helmet", "run"});
  EXPECT_EQ(node.Wait(seconds(20)), 1);
  EXPECT_NE(node.stderr_text().find("body \"helmet\" is not in robot kinema_humanoid"),
            std::string::npos)
      << node.stderr_text();
}

}  // namespace
}  // namespace kinema::retarget
