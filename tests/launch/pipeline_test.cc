// The shipped launch file, end to end: kinema_launch starts generation (a random-weight model
// the test writes with kinema_generation --write-random-model), retarget and sim over ipc
// sockets in a temporary folder; a
// client starts a stream and stops it; robot frames flow with consecutive sequence numbers and
// a final sim report arrives; SIGTERM stops all three nodes cleanly. Run twice: undisturbed, and
// with the retarget node killed (SIGKILL) mid-stream: the launcher restarts it, frames resume,
// and the sim report counts the frames lost meanwhile (input_frames_missing).
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cstdlib>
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

// The pid kinema_launch reported for the latest start of `node`, or -1.
pid_t StartedPid(const std::string& log, const std::string& node) {
  const std::string marker = "started " + node + " (pid ";
  const size_t at = log.rfind(marker);
  if (at == std::string::npos) return -1;
  return static_cast<pid_t>(std::atol(log.c_str() + at + marker.size()));
}

class PipelineLaunchTest : public ::testing::TestWithParam<bool> {};

// Parameter: kill the retarget node with SIGKILL mid-stream.
TEST_P(PipelineLaunchTest, FramesFlowThroughAllThreeNodesAndTheSimReports) {
  std::string pattern = (fs::temp_directory_path() / "kinema_pipeline_XXXXXX").string();
  const std::string dir = mkdtemp(pattern.data());
  testing::ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", dir + "/model"});
  ASSERT_EQ(writer.Wait(60s), 0) << writer.stderr_text();
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, KINEMA_SOURCE_DIR "/launch/pipeline.yaml",
                                  "--set", "run_dir=" + dir, "--set",
                                  "model=" + dir + "/model/model.yaml"});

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
  const bool kill_retarget = GetParam();
  bool killed = false;
  size_t frames_after_restart = 0;
  std::optional<msgs::SimReport> final_report;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline && !final_report) {
    launcher.Drain();  // a full pipe would block the launcher, and the nodes behind it
    if (auto message = robot.Receive(10ms); message && message->topic == "robot/frame") {
      frames.push_back(msgs::DecodeRobotFrame(message->body));
      if (killed) ++frames_after_restart;
      if (kill_retarget && !killed && frames.size() >= 30) {
        // Mid-stream: the launcher restarts it; the generation stream goes on meanwhile.
        const pid_t pid = StartedPid(launcher.stderr_text(), "retarget");
        ASSERT_GT(pid, 0) << launcher.stderr_text();
        ASSERT_EQ(kill(pid, SIGKILL), 0);
        killed = true;
      }
      const bool enough = kill_retarget ? frames_after_restart >= 30 : frames.size() >= 30;
      if (!stopped && enough) {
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
  int restarts_seen = 0;
  for (size_t i = 1; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].stream, "walk");
    if (frames[i].seq <= frames[i - 1].seq && kill_retarget) {
      // A new retarget process counts from 0 again (its first frames may be missed while our
      // subscriber reconnects: ZeroMQ's slow joiner).
      ++restarts_seen;
      continue;
    }
    EXPECT_EQ(frames[i].seq, frames[i - 1].seq + 1) << "robot/frame sequence without gaps";
  }
  EXPECT_EQ(restarts_seen, kill_retarget ? 1 : 0);
  EXPECT_TRUE(frames.back().end_of_stream);
  ASSERT_TRUE(final_report) << "no final sim/report:\n" << launcher.stderr_text();
  EXPECT_GE(final_report->frames, 30u);
  EXPECT_FALSE(final_report->checks.empty());
  if (kill_retarget) {
    // The frames the restart lost are in the report, not hidden.
    EXPECT_GT(final_report->metrics.at("input_frames_missing"), 0) << launcher.stderr_text();
    EXPECT_NE(launcher.stderr_text().find("retarget crashed (killed by signal 9"),
              std::string::npos);
  }

  launcher.Signal(SIGTERM);
  EXPECT_EQ(launcher.Wait(20s), 0) << launcher.stderr_text();
  const std::string& log = launcher.stderr_text();
  for (const char* node : {"generation", "retarget", "sim"}) {
    const int restarts = kill_retarget && std::string(node) == "retarget" ? 1 : 0;
    EXPECT_NE(log.find(std::string("summary: ") + node + ": stopped (exit 0), restarts " +
                       std::to_string(restarts)),
              std::string::npos)
        << log;
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Launch, PipelineLaunchTest, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? "RetargetKilledMidStream" : "Undisturbed";
                         });

}  // namespace
}  // namespace kinema
