// A subscriber of the real kinema_retarget process that stops reading: it loses messages once
// the node's queue towards it is full, and counts exactly what it lost; the node never waits for
// it, and a subscriber that keeps up loses nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "msgs/loss_tracker.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/topics.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"
#include "tests/support/synthesized_frames.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;

TEST(SlowSubscriberTest, LosesOnlyItsOwnMessagesAndCountsThemExactly) {
  zmq::context_t context;
  msgs::Publisher generation(context, {"tcp://127.0.0.1:*"});
  const std::string node_pub =
      "ipc:///tmp/kinema_slow_subscriber_" + std::to_string(getpid()) + "/retarget.pub";
  testing::ChildProcess node({KINEMA_RETARGET_BIN, "--log-level", "warn", "--set",
                              "node.input_endpoints=[" + generation.endpoint() + "]", "--set",
                              "node.pub_endpoint=" + node_pub, "--set", "node.send_hwm=50", "--set",
                              "node.heartbeat_period_s=0.2", "run"});
  msgs::Subscriber healthy(
      context, {{node_pub},
                {std::string(msgs::kRobotFrameTopic), std::string(msgs::kRobotDescriptionTopic),
                 msgs::StatusTopic("retarget")}});
  msgs::SubscriberOptions slow_options{{node_pub}, {std::string(msgs::kRobotFrameTopic)}};
  slow_options.receive_hwm = 10;
  slow_options.socket_buffer_bytes = 4096;
  msgs::Subscriber slow(context, slow_options);
  // Start-up by handshake: the node subscribes to us and we hear its latched description.
  ASSERT_TRUE(generation.WaitForSubscribers(msgs::kSmplFrameTopic, 1, 20s)) << node.stderr_text();
  std::optional<msgs::ReceivedMessage> description;
  for (int i = 0; i < 100 && !description; ++i) description = healthy.Receive(100ms);
  ASSERT_TRUE(description) << node.stderr_text();
  std::this_thread::sleep_for(300ms);  // the slow subscriber's connection is up too

  // About 40 s of walking (clips are at most 10 s): more than the queues towards the slow
  // subscriber hold.
  std::vector<msgs::SmplFrame> frames;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    for (msgs::SmplFrame& f : testing::SynthesizedFrames("walk_forward", seed, 8.0, 9.0)) {
      f.stream = "walk_forward";
      f.frame = frames.size();
      frames.push_back(std::move(f));
    }
  }
  frames.back().end_of_stream = true;
  std::vector<msgs::SmplFrame> probe = testing::SynthesizedFrames("stand_idle", 6, 1.5, 2.0);
  probe.back().end_of_stream = true;
  uint64_t seq = 0;
  uint64_t healthy_frames = 0;
  msgs::LossTracker healthy_losses;
  uint64_t dropped_reported = 0;
  const auto read_healthy = [&] {
    while (auto m = healthy.Receive(0ms)) {
      if (m->topic == msgs::kRobotFrameTopic) {
        const msgs::RobotFrame f = msgs::DecodeRobotFrame(m->body);
        healthy_losses.Observe(m->topic, f.incarnation, f.seq);
        ++healthy_frames;
      } else if (m->topic == msgs::StatusTopic("retarget")) {
        dropped_reported = msgs::DecodeNodeStatus(m->body).counters.dropped;
      }
    }
  };
  const auto send = [&](std::vector<msgs::SmplFrame>& stream) {
    for (msgs::SmplFrame& f : stream) {
      f.seq = seq++;
      ASSERT_TRUE(generation.Publish(msgs::kSmplFrameTopic, msgs::Encode(f)));
      generation.ProcessSubscriptions();
      std::this_thread::sleep_for(3ms);  // ~10x real time, within what the node keeps up with
      read_healthy();
    }
  };
  send(frames);
  const uint64_t total = frames.size() + probe.size();
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (healthy_frames < frames.size() && std::chrono::steady_clock::now() < deadline) {
    read_healthy();
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(healthy_frames, frames.size()) << node.stderr_text();

  // The slow one reads what it was left, then the probe stream shows it the rest as a gap.
  msgs::LossTracker slow_losses;
  uint64_t slow_frames = 0;
  const auto read_slow = [&](std::chrono::milliseconds wait) {
    while (auto m = slow.Receive(wait)) {
      const msgs::RobotFrame f = msgs::DecodeRobotFrame(m->body);
      const msgs::LossTracker::StreamPosition position{f.stream, f.frame, f.end_of_stream};
      slow_losses.Observe(m->topic, f.incarnation, f.seq, &position);
      ++slow_frames;
    }
  };
  read_slow(200ms);
  send(probe);
  while (healthy_frames < total && std::chrono::steady_clock::now() < deadline) {
    read_healthy();
    std::this_thread::sleep_for(5ms);
  }
  read_slow(500ms);

  EXPECT_EQ(healthy_frames, total);
  EXPECT_EQ(healthy_losses.lost(), 0u);
  EXPECT_LT(slow_frames, frames.size()) << "the slow subscriber should have lost messages";
  EXPECT_GT(slow_losses.lost(), 0u);
  EXPECT_EQ(slow_frames + slow_losses.lost(), total);
  // The node never waited for it, and did not count its losses as its own.
  std::this_thread::sleep_for(400ms);
  read_healthy();
  EXPECT_EQ(dropped_reported, 0u);
  node.Signal(SIGTERM);
  EXPECT_EQ(node.Wait(20s), 0) << node.stderr_text();
}

}  // namespace
}  // namespace kinema
