// kill -9 of each node mid-stream, in the shipped pipeline (kinema_launch launch/pipeline.yaml
// with a random-weight model, over ipc sockets in a temporary folder). What must hold each time:
// the launcher restarts the node; what was lost is counted exactly where it was lost, downstream
// (the sim's report, `kinema_topic hz`); the stream ends exactly once, with the reason when it did
// not end normally; no report is overwritten.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <zmq.hpp>

#include "msgs/loss_tracker.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The pid kinema_launch reported for the latest start of `node`, or -1.
pid_t StartedPid(const std::string& log, const std::string& node) {
  const std::string marker = "started " + node + " (pid ";
  const size_t at = log.rfind(marker);
  if (at == std::string::npos) return -1;
  return static_cast<pid_t>(std::atol(log.c_str() + at + marker.size()));
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The pipeline under test, with the test's own subscribers on every node's topics.
class PipelineUnderFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "kinema_faults_XXXXXX").string();
    dir_ = mkdtemp(pattern.data());
    testing::ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", dir_ + "/model"});
    ASSERT_EQ(writer.Wait(60s), 0) << writer.stderr_text();
    launcher_ = std::make_unique<testing::ChildProcess>(std::vector<std::string>{
        KINEMA_LAUNCH_BIN, KINEMA_SOURCE_DIR "/launch/pipeline.yaml", "--set", "run_dir=" + dir_,
        "--set", "model=" + dir_ + "/model/model.yaml"});
    smpl_ = std::make_unique<msgs::Subscriber>(
        context_, msgs::SubscriberOptions{{"ipc://" + dir_ + "/generation.pub"},
                                          {"motion/smpl", "generation/status"}});
    robot_ = std::make_unique<msgs::Subscriber>(
        context_, msgs::SubscriberOptions{{"ipc://" + dir_ + "/retarget.pub"},
                                          {"robot/frame", "retarget/status"}});
    sim_ = std::make_unique<msgs::Subscriber>(
        context_,
        msgs::SubscriberOptions{{"ipc://" + dir_ + "/sim.pub"}, {"sim/report", "sim/status"}});
    for (msgs::Subscriber* s : {smpl_.get(), robot_.get(), sim_.get()}) {
      std::optional<msgs::ReceivedMessage> status;
      for (int i = 0; i < 300 && !status; ++i) {
        launcher_->Drain();
        status = s->Receive(100ms);
      }
      ASSERT_TRUE(status) << "no heartbeat:\n" << launcher_->stderr_text();
    }
    client_ = std::make_unique<msgs::CommandClient>(context_, "ipc://" + dir_ + "/generation.cmd");
  }

  void TearDown() override {
    if (launcher_) {
      launcher_->Signal(SIGTERM);
      EXPECT_EQ(launcher_->Wait(30s), 0) << launcher_->stderr_text();
    }
    fs::remove_all(dir_);
  }

  msgs::CommandReply Send(msgs::CommandAction action, const std::string& stream) {
    msgs::MotionCommand command;
    command.stream = stream;
    command.action = action;
    if (action == msgs::CommandAction::kStart) {
      command.text = "a person walks forward";
      command.seed = 3;
    }
    for (int attempt = 0; attempt < 300; ++attempt) {
      launcher_->Drain();
      if (auto reply = client_->Request(msgs::Encode(command), 100ms)) {
        return msgs::DecodeCommandReply(*reply);
      }
    }
    ADD_FAILURE() << "no reply from the generation node:\n" << launcher_->stderr_text();
    return msgs::CommandReply{};
  }

  // Takes every message the test's subscribers have, for `duration`, or until `done` says so.
  void Pump(std::chrono::milliseconds duration, const std::function<bool()>& done = nullptr) {
    const auto deadline = Clock::now() + duration;
    while (Clock::now() < deadline && !(done && done())) {
      launcher_->Drain();  // a full pipe would block the launcher, and the nodes behind it
      bool any = false;
      while (auto m = smpl_->Receive(0ms)) {
        any = true;
        if (m->topic == "motion/smpl") smpl_frames_.push_back(msgs::DecodeSmplFrame(m->body));
      }
      while (auto m = robot_->Receive(0ms)) {
        any = true;
        if (m->topic == "robot/frame") robot_frames_.push_back(msgs::DecodeRobotFrame(m->body));
      }
      while (auto m = sim_->Receive(0ms)) {
        any = true;
        if (m->topic == "sim/report") {
          msgs::SimReport report = msgs::DecodeSimReport(m->body);
          if (report.final) final_reports_.push_back(std::move(report));
        }
      }
      if (!any) {
        zmq::pollitem_t items[] = {{robot_->socket().handle(), 0, ZMQ_POLLIN, 0},
                                   {sim_->socket().handle(), 0, ZMQ_POLLIN, 0},
                                   {smpl_->socket().handle(), 0, ZMQ_POLLIN, 0}};
        zmq::poll(items, 3, 10ms);
      }
    }
  }

  size_t RobotFramesOf(const std::string& stream) const {
    size_t n = 0;
    for (const msgs::RobotFrame& f : robot_frames_) n += f.stream == stream ? 1 : 0;
    return n;
  }
  const msgs::RobotFrame* RobotEnd(const std::string& stream) const {
    for (const msgs::RobotFrame& f : robot_frames_) {
      if (f.stream == stream && f.end_of_stream) return &f;
    }
    return nullptr;
  }
  std::vector<msgs::SimReport> FinalReportsOf(const std::string& stream) const {
    std::vector<msgs::SimReport> reports;
    for (const msgs::SimReport& r : final_reports_) {
      if (r.stream == stream) reports.push_back(r);
    }
    return reports;
  }
  // The stream's report.json in `folder` once the sim has written it.
  std::optional<nlohmann::json> ReportJson(const std::string& folder) {
    const fs::path path = fs::path(dir_) / "reports" / folder / "report.json";
    for (int i = 0; i < 200 && !fs::exists(path); ++i) Pump(50ms);
    if (!fs::exists(path)) return std::nullopt;
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  }
  std::set<std::string> ReportFolders() const {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(fs::path(dir_) / "reports")) {
      names.insert(entry.path().filename().string());
    }
    return names;
  }
  void Kill(const std::string& node) {
    const pid_t pid = StartedPid(launcher_->stderr_text(), node);
    ASSERT_GT(pid, 0) << launcher_->stderr_text();
    ASSERT_EQ(kill(pid, SIGKILL), 0);
    // The launcher notices and starts it again.
    const std::string restarted = "started " + node + " (pid ";
    const size_t starts = Count(launcher_->stderr_text(), restarted);
    for (int i = 0; i < 300 && Count(launcher_->stderr_text(), restarted) == starts; ++i) {
      Pump(50ms);
    }
    ASSERT_GT(Count(launcher_->stderr_text(), restarted), starts) << launcher_->stderr_text();
  }
  double Metric(const msgs::SimReport& report, const std::string& name) const {
    const auto it = report.metrics.find(name);
    return it == report.metrics.end() ? -1.0 : it->second;
  }

  std::string dir_;
  zmq::context_t context_{1};
  std::unique_ptr<testing::ChildProcess> launcher_;
  std::unique_ptr<msgs::Subscriber> smpl_, robot_, sim_;
  std::unique_ptr<msgs::CommandClient> client_;
  std::vector<msgs::SmplFrame> smpl_frames_;
  std::vector<msgs::RobotFrame> robot_frames_;
  std::vector<msgs::SimReport> final_reports_;
};

// The retarget node dies mid-stream and comes back while the generation stream goes on: the
// sim keeps the stream (one report), and both the sim and `kinema_topic hz` count the frames
// lost in between; hz sees the restart as a restart.
TEST_F(PipelineUnderFaults, RetargetKilledMidStreamLossIsCountedDownstream) {
  testing::ChildProcess hz(
      {KINEMA_TOPIC_BIN, "hz", "robot/frame", "-e", "ipc://" + dir_ + "/retarget.pub"});
  Pump(1500ms);  // hz connected
  ASSERT_TRUE(Send(msgs::CommandAction::kStart, "walk").accepted);
  Pump(30s, [&] { return RobotFramesOf("walk") >= 40; });
  ASSERT_GE(RobotFramesOf("walk"), 40u) << launcher_->stderr_text();
  ASSERT_NO_FATAL_FAILURE(Kill("retarget"));
  const size_t before = RobotFramesOf("walk");
  Pump(30s, [&] { return RobotFramesOf("walk") >= before + 40; });
  ASSERT_GE(RobotFramesOf("walk"), before + 40) << launcher_->stderr_text();
  ASSERT_TRUE(Send(msgs::CommandAction::kStop, "walk").accepted);
  Pump(30s, [&] { return !FinalReportsOf("walk").empty(); });
  Pump(1500ms);  // hz prints a line after the last frame
  hz.Signal(SIGINT);
  ASSERT_EQ(hz.Wait(10s), 0) << hz.stderr_text();

  const msgs::RobotFrame* end = RobotEnd("walk");
  ASSERT_NE(end, nullptr);
  EXPECT_EQ(end->end_reason, "");  // a normal end: the client's stop
  const std::vector<msgs::SimReport> reports = FinalReportsOf("walk");
  ASSERT_EQ(reports.size(), 1u) << launcher_->stderr_text();
  const msgs::SimReport& report = reports.front();
  EXPECT_EQ(report.end_reason, "");
  // Every index from the first to the last is either validated or counted missing.
  const double accepted = Metric(report, "input_frames_accepted");
  const double missing = Metric(report, "input_frames_missing");
  EXPECT_EQ(Metric(report, "input_first_frame"), 0);
  EXPECT_EQ(accepted + missing, static_cast<double>(end->frame + 1));
  EXPECT_GT(missing, 0);
  // The generation node published every frame, so every missing one was lost at the retarget.
  EXPECT_EQ(smpl_frames_.back().frame, end->frame);

  // hz: "... lost L  reordered 0  restarts 1  total T", and T + L covers the whole stream.
  const std::string& out = hz.stdout_text();
  const size_t at = out.rfind("robot/frame: ");
  ASSERT_NE(at, std::string::npos) << out;
  const std::string line = out.substr(at, out.find('\n', at) - at);
  unsigned long long lost = 0, reordered = 0, restarts = 0, total = 0;
  const size_t tail = line.find("lost ");
  ASSERT_NE(tail, std::string::npos) << line;
  ASSERT_EQ(std::sscanf(line.c_str() + tail, "lost %llu  reordered %llu  restarts %llu  total %llu",
                        &lost, &reordered, &restarts, &total),
            4)
      << line;
  std::printf(
      "retarget killed: stream of %llu frames; the sim validated %.0f and counted %.0f "
      "missing; kinema_topic hz got %llu and counted %llu lost, %llu restart\n",
      static_cast<unsigned long long>(end->frame + 1), accepted, missing, total, lost, restarts);
  EXPECT_EQ(restarts, 1u) << line;
  EXPECT_EQ(reordered, 0u) << line;
  EXPECT_GT(lost, 0u) << line;
  EXPECT_EQ(total + lost, end->frame + 1) << line;
  EXPECT_EQ(ReportFolders(), std::set<std::string>{"walk"});
}

// The generation node dies mid-stream: the retarget node ends the stream ("producer lost"), the
// sim writes one report with that reason, late frames do not make a new stream, and the same id
// started again on the restarted node gets a report folder of its own.
TEST_F(PipelineUnderFaults, GenerationKilledMidStreamEndsTheStreamOnceWithAReason) {
  ASSERT_TRUE(Send(msgs::CommandAction::kStart, "walk").accepted);
  Pump(30s, [&] { return RobotFramesOf("walk") >= 40; });
  ASSERT_GE(RobotFramesOf("walk"), 40u) << launcher_->stderr_text();
  ASSERT_NO_FATAL_FAILURE(Kill("generation"));
  Pump(20s, [&] { return !FinalReportsOf("walk").empty(); });
  const msgs::RobotFrame* end = RobotEnd("walk");
  ASSERT_NE(end, nullptr) << "the retarget node did not end the stream";
  EXPECT_EQ(end->end_reason.rfind("producer lost", 0), 0u) << end->end_reason;
  std::printf("generation killed: the stream ended at frame %llu, \"%s\"\n",
              static_cast<unsigned long long>(end->frame), end->end_reason.c_str());
  std::vector<msgs::SimReport> reports = FinalReportsOf("walk");
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports.front().end_reason.rfind("producer lost", 0), 0u) << reports.front().end_reason;
  const std::optional<nlohmann::json> json = ReportJson("walk");
  ASSERT_TRUE(json);
  EXPECT_EQ(json->at("end_reason").get<std::string>().rfind("producer lost", 0), 0u);

  // Long past every timeout: nothing more for the ended stream.
  Pump(5s);
  EXPECT_EQ(FinalReportsOf("walk").size(), 1u);
  size_t ends = 0;
  for (const msgs::RobotFrame& f : robot_frames_) ends += f.stream == "walk" && f.end_of_stream;
  EXPECT_EQ(ends, 1u);

  // The same id again, on the restarted generation node: a new stream, its own report.
  ASSERT_TRUE(Send(msgs::CommandAction::kStart, "walk").accepted);
  const size_t frames_before = RobotFramesOf("walk");
  Pump(30s, [&] { return RobotFramesOf("walk") >= frames_before + 30; });
  ASSERT_TRUE(Send(msgs::CommandAction::kStop, "walk").accepted);
  Pump(30s, [&] { return FinalReportsOf("walk").size() >= 2; });
  reports = FinalReportsOf("walk");
  ASSERT_EQ(reports.size(), 2u) << launcher_->stderr_text();
  EXPECT_EQ(reports.back().end_reason, "");
  ASSERT_TRUE(ReportJson("walk+2"));
  EXPECT_EQ(ReportFolders(), (std::set<std::string>{"walk", "walk+2"}));
}

// The sim node dies mid-stream: its successor joins the stream where it is, says from which
// frame, counts nothing before it as missing, and writes the stream's report.
TEST_F(PipelineUnderFaults, SimKilledMidStreamItsSuccessorReportsFromWhereItJoined) {
  ASSERT_TRUE(Send(msgs::CommandAction::kStart, "walk").accepted);
  Pump(30s, [&] { return RobotFramesOf("walk") >= 40; });
  ASSERT_NO_FATAL_FAILURE(Kill("sim"));
  const size_t before = RobotFramesOf("walk");
  Pump(30s, [&] { return RobotFramesOf("walk") >= before + 60; });
  ASSERT_TRUE(Send(msgs::CommandAction::kStop, "walk").accepted);
  Pump(30s, [&] { return !FinalReportsOf("walk").empty(); });
  const std::vector<msgs::SimReport> reports = FinalReportsOf("walk");
  ASSERT_EQ(reports.size(), 1u) << launcher_->stderr_text();
  const msgs::RobotFrame* end = RobotEnd("walk");
  ASSERT_NE(end, nullptr);
  const double first = Metric(reports.front(), "input_first_frame");
  std::printf(
      "sim killed: its successor joined at frame %.0f of %llu, validated %.0f, counted %.0f "
      "missing\n",
      first, static_cast<unsigned long long>(end->frame + 1),
      Metric(reports.front(), "input_frames_accepted"),
      Metric(reports.front(), "input_frames_missing"));
  EXPECT_GT(first, 40);
  EXPECT_EQ(Metric(reports.front(), "input_frames_accepted") +
                Metric(reports.front(), "input_frames_missing"),
            static_cast<double>(end->frame + 1) - first);
  ASSERT_TRUE(ReportJson("walk"));
}

}  // namespace
}  // namespace kinema
