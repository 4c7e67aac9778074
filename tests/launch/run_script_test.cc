// The README's main command, launch/run.sh, end to end from a built tree: the three nodes under
// kinema_launch, the recorder, one short prompt (2 s) with a random-weight model, the sim report
// with pictures, the exports and the summary. The verdict of a random model may be FAIL: the test
// checks the files, their contents against the recording, the summary and the exit status
// (0 PASS or 3 FAIL, matching the summary), and that every node was stopped cleanly.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "model/motion/bvh.h"
#include "msgs/recorded_streams.h"
#include "tests/support/child_process.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(LaunchRunScriptTest, OnePromptEndToEndGivesEveryFileAndAVerdict) {
  std::string pattern = (fs::temp_directory_path() / "kinema_run_test_XXXXXX").string();
  const std::string dir = mkdtemp(pattern.data());
  testing::ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", dir + "/model"});
  ASSERT_EQ(writer.Wait(60s), 0) << writer.stderr_text();

  const std::string out = dir + "/out";
  const auto start = std::chrono::steady_clock::now();
  testing::ChildProcess run({"/bin/bash", KINEMA_SOURCE_DIR "/launch/run.sh", "--no-setup",
                             "--build-dir", KINEMA_BUILD_DIR, "--out", out, "--model",
                             dir + "/model/model.yaml", "--max-duration", "2",
                             "a person walks forward"});
  const int status = run.Wait(180s);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string log = run.stdout_text() + run.stderr_text();
  ASSERT_TRUE(status == 0 || status == 3) << "status " << status << "\n" << log;
  EXPECT_LT(seconds, 120.0) << log;
  EXPECT_NE(run.stdout_text().find(status == 0 ? "Kinema: PASS" : "Kinema: FAIL"),
            std::string::npos)
      << log;
  EXPECT_NE(run.stdout_text().find("\"a person walks forward\""), std::string::npos) << log;
  EXPECT_NE(run.stdout_text().find("frames: "), std::string::npos) << log;

  const std::string report = out + "/report/demo";
  for (const std::string& file :
       {out + "/recording.kbag", out + "/motion_smpl.bvh", out + "/robot_motion.csv",
        report + "/report.json", report + "/report.md", report + "/plot_kinematics.png",
        report + "/plot_physics.png", report + "/contact_sheet.png", report + "/motion.mp4"}) {
    EXPECT_TRUE(fs::exists(file) && fs::file_size(file) > 0) << file << "\n" << log;
  }

  // The exports hold the recording's frames.
  const msgs::RecordedSmplStream smpl = msgs::ReadSmplStream(out + "/recording.kbag", "demo");
  EXPECT_GE(smpl.frames.size(), 30u) << "2 s of motion at 30 fps, at least 1 s of it";
  EXPECT_TRUE(smpl.frames.back().end_of_stream);
  const model::BvhMotion bvh = model::ReadBvh(out + "/motion_smpl.bvh");
  EXPECT_EQ(bvh.frame_count(), static_cast<int>(smpl.frames.size()));
  const msgs::RecordedRobotStream robot = msgs::ReadRobotStream(out + "/recording.kbag", "demo");
  const std::vector<std::string> csv = Lines(out + "/robot_motion.csv");
  ASSERT_GE(csv.size(), 2u);
  EXPECT_EQ(csv.size(), robot.frames.size() + 2) << "comment, header, one row per frame";
  EXPECT_NE(csv[1].find("root_qz," + robot.description.joint_names.front()), std::string::npos);

  // Every node was stopped cleanly at the end.
  const std::string launch_log = [&] {
    std::string text;
    for (const std::string& line : Lines(out + "/launch.log")) text += line + "\n";
    return text;
  }();
  for (const char* node : {"generation", "retarget", "sim"}) {
    EXPECT_NE(launch_log.find(std::string("summary: ") + node + ": stopped (exit 0)"),
              std::string::npos)
        << launch_log;
  }
  fs::remove_all(dir);
}

// The README's main command as a new user runs it: the shipped model, the default prompts
// ("a person walks forward", then "a person turns left and waves"), the default robot. Its
// report must pass.
TEST(LaunchRunScriptTest, TheDefaultModelAndPromptsGiveAPassingReport) {
  std::string pattern = (fs::temp_directory_path() / "kinema_run_default_XXXXXX").string();
  const std::string dir = mkdtemp(pattern.data());
  testing::ChildProcess run({"/bin/bash", KINEMA_SOURCE_DIR "/launch/run.sh", "--no-setup",
                             "--build-dir", KINEMA_BUILD_DIR, "--out", dir + "/out"});
  const int status = run.Wait(180s);
  const std::string log = run.stdout_text() + run.stderr_text();
  EXPECT_EQ(status, 0) << log;
  EXPECT_NE(run.stdout_text().find("Kinema: PASS"), std::string::npos) << log;
  EXPECT_NE(run.stdout_text().find("\"a person turns left and waves\""), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir + "/out/report/demo/motion.mp4")) << log;
  if (::testing::Test::HasFailure()) {
    std::printf("the run's files (report, recording, logs) are kept in %s\n", dir.c_str());
  } else {
    fs::remove_all(dir);
  }
}

TEST(LaunchRunScriptTest, InteractivePromptsFromStdinThenTheSameExportAndSummary) {
  std::string pattern = (fs::temp_directory_path() / "kinema_run_test_XXXXXX").string();
  const std::string dir = mkdtemp(pattern.data());
  testing::ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", dir + "/model"});
  ASSERT_EQ(writer.Wait(60s), 0) << writer.stderr_text();
  // Two prompts, then the end of the input: start, append, stop.
  const std::string script =
      "(echo 'a person walks forward'; echo 'a person waves'; sleep 1) | "
      "/bin/bash \"$0\" --no-setup --interactive --build-dir \"$1\" "
      "--out \"$2\" --model \"$3\" --max-duration 2";
  testing::ChildProcess run({"/bin/sh", "-c", script, KINEMA_SOURCE_DIR "/launch/run.sh",
                             KINEMA_BUILD_DIR, dir + "/out", dir + "/model/model.yaml"});
  const int status = run.Wait(180s);
  const std::string log = run.stdout_text() + run.stderr_text();
  ASSERT_TRUE(status == 0 || status == 3) << "status " << status << "\n" << log;
  const std::string out = run.stdout_text();
  const size_t start = out.find("start \"a person walks forward\" on stream \"demo\": accepted");
  const size_t append = out.find("append \"a person waves\" on stream \"demo\": accepted");
  const size_t stop = out.find("stop on stream \"demo\": accepted");
  EXPECT_NE(start, std::string::npos) << log;
  EXPECT_NE(append, std::string::npos) << log;
  EXPECT_NE(stop, std::string::npos) << log;
  EXPECT_NE(out.find(status == 0 ? "Kinema: PASS" : "Kinema: FAIL"), std::string::npos) << log;
  const msgs::RecordedSmplStream smpl = msgs::ReadSmplStream(dir + "/out/recording.kbag", "demo");
  EXPECT_EQ(model::ReadBvh(dir + "/out/motion_smpl.bvh").frame_count(),
            static_cast<int>(smpl.frames.size()));
  EXPECT_TRUE(fs::exists(dir + "/out/report/demo/report.json")) << log;
  fs::remove_all(dir);
}

// A loopback port no one listens on now.
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof address;
  bind(fd, reinterpret_cast<sockaddr*>(&address), size);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size);
  close(fd);
  return ntohs(address.sin_port);
}

// The status line of GET / on 127.0.0.1:port ("" when nothing answers).
std::string HttpStatusLine(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string reply;
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0) {
    const std::string request = "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    if (write(fd, request.data(), request.size()) == static_cast<ssize_t>(request.size())) {
      char buffer[4096];
      ssize_t n;
      while ((n = read(fd, buffer, sizeof buffer)) > 0) reply.append(buffer, n);
    }
  }
  close(fd);
  return reply.substr(0, reply.find("\r\n"));
}

TEST(LaunchRunScriptTest, WebServesTheConsoleUntilStopped) {
  std::string pattern = (fs::temp_directory_path() / "kinema_run_test_XXXXXX").string();
  const std::string dir = mkdtemp(pattern.data());
  testing::ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", dir + "/model"});
  ASSERT_EQ(writer.Wait(60s), 0) << writer.stderr_text();
  const int port = FreePort();
  testing::ChildProcess run({"/bin/bash", KINEMA_SOURCE_DIR "/launch/run.sh", "--no-setup",
                             "--build-dir", KINEMA_BUILD_DIR, "--out", dir + "/out", "--model",
                             dir + "/model/model.yaml", "--web", "--web-port",
                             std::to_string(port)});
  const std::string url = "the web console: http://127.0.0.1:" + std::to_string(port) + "/";
  ASSERT_TRUE(run.WaitForOutput(url, 120s)) << run.stdout_text() << run.stderr_text();
  EXPECT_EQ(HttpStatusLine(port), "HTTP/1.1 200 OK");
  // It runs until told to stop, then stops everything and says what it leaves.
  EXPECT_EQ(run.Wait(2s), -1);
  run.Signal(SIGTERM);
  EXPECT_EQ(run.Wait(60s), 0) << run.stdout_text() << run.stderr_text();
  EXPECT_NE(run.stdout_text().find("Kinema web console run"), std::string::npos);
  EXPECT_NE(run.stdout_text().find("no stream finished"), std::string::npos);
  EXPECT_EQ(HttpStatusLine(port), "");  // the console is gone
  fs::remove_all(dir);
}

TEST(LaunchRunScriptTest, BadCommandLinesExitTwoNamingTheOption) {
  testing::ChildProcess web_prompts(
      {"/bin/bash", KINEMA_SOURCE_DIR "/launch/run.sh", "--no-setup", "--web", "a person waves"});
  EXPECT_EQ(web_prompts.Wait(30s), 2);
  EXPECT_NE(web_prompts.stderr_text().find("--web takes its prompts from the page"),
            std::string::npos)
      << web_prompts.stderr_text();
  testing::ChildProcess web_port(
      {"/bin/bash", KINEMA_SOURCE_DIR "/launch/run.sh", "--no-setup", "--web", "--web-port", "0"});
  EXPECT_EQ(web_port.Wait(30s), 2);
  EXPECT_NE(web_port.stderr_text().find("--web-port must be a port number"), std::string::npos);
  testing::ChildProcess run(
      {"/bin/bash", KINEMA_SOURCE_DIR "/launch/run.sh", "--no-setup", "--max-duration", "soon"});
  EXPECT_EQ(run.Wait(30s), 2);
  EXPECT_NE(run.stderr_text().find("--max-duration"), std::string::npos) << run.stderr_text();
  testing::ChildProcess unknown({"/bin/bash", KINEMA_SOURCE_DIR "/launch/run.sh", "--fast"});
  EXPECT_EQ(unknown.Wait(30s), 2);
  EXPECT_NE(unknown.stderr_text().find("unknown option '--fast'"), std::string::npos);
  // A stream id must be a file name on every node (msgs/README.md).
  for (const std::string& id :
       std::vector<std::string>{".hidden", "-x", "a b", std::string(65, 'a')}) {
    testing::ChildProcess stream(
        {"/bin/bash", KINEMA_SOURCE_DIR "/launch/run.sh", "--no-setup", "--stream", id});
    EXPECT_EQ(stream.Wait(30s), 2) << id;
    EXPECT_NE(stream.stderr_text().find("--stream must be 1 to 64 letters"), std::string::npos)
        << stream.stderr_text();
  }
}

}  // namespace
}  // namespace kinema
