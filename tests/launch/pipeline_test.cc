// The shipped launch file, end to end: kinema_launch starts generation (a random-weight model,
// written by its prepare step), retarget and sim over ipc sockets in a temporary folder; a
// client starts a stream and stops it; robot frames flow with consecutive sequence numbers and
// a final sim report arrives; SIGTERM stops all three nodes cleanly.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <zmq.hpp>

#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(PipelineLaunchTest, FramesFlowThroughAllThreeNodesAndTheSimReports) {
  std::string pattern = (fs::temp_directory_path() / "kinema_pipeline_XXXXXX").string();
  const std::string dir = mkdtemp(pattern.data());
  testing::ChildProcess launcher(
      {KINEMA_LAUNCH_BIN, KINEMA_SOURCE_DIR "/launch/pipeline.yaml", "--set", "run_dir=" + dir});

  zmq::context_t context(1);
  msgs::Subscriber robot(context,
                         {{"ipc://" + dir + "/retarget.pub"}, {"robot/frame", "retarget/status"}});
  msgs::Subscriber sim(context, {{"ipc://" + dir + "/sim.pub"}, {"sim/report", "sim/status"}});
  // Heartbeats of both: our subscriptions are in place before the stream starts.
  for (msgs::Subscriber* s : {&robot, &sim}) {
    std::optional<msgs::ReceivedMessage> status;
    for (int i = 0; i < 300 && !status; ++i) {
      launcher.Drain();
      status = s->Receive(100ms);
    }
    ASSERT_TRUE(status) << "no heartbeat:\n" << launcher.stderr_text();
  }

  msgs::CommandClient client(context, "ipc://" + dir + "/generation.cmd");
  const auto send = [&](msgs::CommandAction action) {
    msgs::MotionCommand command;
    command.stream = "walk";
    command.action = action;
    command.text = action == msgs::CommandAction::kStart ? "a person walks forward" : "";
    if (action == msgs::CommandAction::kStart) command.seed = 3;
    for (int attempt = 0; attempt < 300; ++attempt) {
      launcher.Drain();
      if (auto reply = client.Request(msgs::Encode(command), 100ms)) {
        return msgs::DecodeCommandReply(*reply);
      }
    }
    ADD_FAILURE() << "no reply from the generation node:\n" << launcher.stderr_text();
    return msgs::CommandReply{};
  };
  const msgs::CommandReply started = send(msgs::CommandAction::kStart);
  ASSERT_TRUE(started.accepted) << started.reason;

  std::vector<msgs::RobotFrame> frames;
  bool stopped = false;
  std::optional<msgs::SimReport> final_report;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline && !final_report) {
    launcher.Drain();  // a full pipe would block the launcher, and the nodes behind it
    if (auto message = robot.Receive(10ms); message && message->topic == "robot/frame") {
      frames.push_back(msgs::DecodeRobotFrame(message->body));
      if (!stopped && frames.size() >= 30) {
        const msgs::CommandReply reply = send(msgs::CommandAction::kStop);
        ASSERT_TRUE(reply.accepted) << reply.reason;
        stopped = true;
      }
    }
    if (auto message = sim.Receive(0ms); message && message->topic == "sim/report") {
      msgs::SimReport report = msgs::DecodeSimReport(message->body);
      if (report.final && report.stream == "walk") final_report = std::move(report);
    }
  }
  ASSERT_GE(frames.size(), 30u) << launcher.stderr_text();
  for (size_t i = 1; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].seq, frames[i - 1].seq + 1) << "robot/frame sequence without gaps";
    EXPECT_EQ(frames[i].stream, "walk");
  }
  EXPECT_TRUE(frames.back().end_of_stream);
  ASSERT_TRUE(final_report) << "no final sim/report:\n" << launcher.stderr_text();
  EXPECT_GE(final_report->frames, 30u);
  EXPECT_FALSE(final_report->checks.empty());

  launcher.Signal(SIGTERM);
  EXPECT_EQ(launcher.Wait(20s), 0) << launcher.stderr_text();
  const std::string& log = launcher.stderr_text();
  for (const char* node : {"generation", "retarget", "sim"}) {
    EXPECT_NE(log.find(std::string("summary: ") + node + ": stopped (exit 0), restarts 0"),
              std::string::npos)
        << log;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace kinema
