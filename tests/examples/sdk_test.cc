// The SDK as an outside project sees it. This build is installed with `cmake --install`,
// examples/cpp is configured and built against the installed tree alone
// (find_package(Kinema 0.2 REQUIRED COMPONENTS msgs)), and both example clients, robot_frames
// and examples/python/kinema_client.py, run against the real nodes (launch/pipeline.yaml, a
// random-weight model, sockets in a fresh folder): the frames of their streams, the replies,
// rejections with the node's reason, no reply, bad command lines, and their exit statuses. The
// Python client is also checked on its own: its commands are byte for byte msgs::Encode's, it
// decodes a reply and names both versions of a newer message, and a timed-out request does not
// leave it stuck.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "msgs/motion_command.h"
#include "msgs/robot_description.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr char kPython[] = "/usr/bin/python3";  // Debian's, with python3-zmq and python3-msgpack
constexpr char kClient[] = KINEMA_SOURCE_DIR "/examples/python/kinema_client.py";

// A program that ran to its end (status -1: it was killed at the timeout).
struct Finished {
  int status = -1;
  std::string out;
  std::string err;
  std::string report;  // the command line, status and output: for failure messages
};

// Runs `argv` to its end or `timeout`. Meanwhile `launcher` (if given) is drained: the nodes
// behind it block when its pipes are full.
Finished RunToEnd(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
                  testing::ChildProcess* launcher = nullptr) {
  testing::ChildProcess child(argv);
  const auto deadline = Clock::now() + timeout;
  int status = -1;
  while ((status = child.Wait(50ms)) == -1 && Clock::now() < deadline) {
    if (launcher != nullptr) launcher->Drain();
  }
  std::ostringstream report;
  for (const std::string& arg : argv) report << "'" << arg << "' ";
  report << "\nexited with " << status << " (-1: killed after " << timeout.count()
         << " ms)\n--- stdout:\n"
         << child.stdout_text() << "--- stderr:\n"
         << child.stderr_text();
  return {status, child.stdout_text(), child.stderr_text(), report.str()};
}

// The lines of `text` that start with `prefix`.
std::vector<std::string> LinesStartingWith(const std::string& text, const std::string& prefix) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0) lines.push_back(line);
  }
  return lines;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::string Hex(const std::string& bytes) {
  std::string hex;
  char digits[3];
  for (unsigned char c : bytes) {
    std::snprintf(digits, sizeof(digits), "%02x", c);
    hex += digits;
  }
  return hex;
}

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Runs Python code that has imported the client as `k` (-B: no __pycache__ in the source tree).
Finished RunPython(const std::string& code, const std::vector<std::string>& args = {}) {
  std::vector<std::string> argv = {kPython, "-B", "-c",
                                   "import sys\nsys.path.insert(0, '" KINEMA_SOURCE_DIR
                                   "/examples/python')\nimport kinema_client as k\n" +
                                       code};
  argv.insert(argv.end(), args.begin(), args.end());
  return RunToEnd(argv, 30s);
}

// A fresh folder under the temporary directory, removed at the end of the test.
class TemporaryFolder {
 public:
  explicit TemporaryFolder(const std::string& prefix) {
    std::string pattern = (fs::temp_directory_path() / (prefix + "XXXXXX")).string();
    path_ = mkdtemp(pattern.data());
  }
  ~TemporaryFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// (a, b) Installs this build into `prefix`, then configures and builds examples/cpp against it
// in `build`, as an outside project does. Prints how long each step took.
void InstallAndBuildExample(const fs::path& prefix, const fs::path& build) {
  const auto start = Clock::now();
  const Finished install = RunToEnd(
      {KINEMA_CMAKE_COMMAND, "--install", KINEMA_BUILD_DIR, "--prefix", prefix.string()}, 300s);
  ASSERT_EQ(install.status, 0) << "cmake --install failed (is everything built?):\n"
                               << install.report;
  for (const char* file :
       {"include/kinema/msgs/transport.h", "include/kinema/msgs/wire/reader.h",
        "lib/libkinema_msgs.a", "lib/cmake/Kinema/KinemaConfig.cmake",
        "lib/cmake/Kinema/KinemaConfigVersion.cmake", "lib/cmake/Kinema/Kinema_msgs.cmake"}) {
    EXPECT_TRUE(fs::exists(prefix / file)) << file << " is not installed:\n" << install.report;
  }
  const double install_s = SecondsSince(start);

  const auto configure_start = Clock::now();
  std::vector<std::string> configure = {KINEMA_CMAKE_COMMAND,
                                        "-S",
                                        KINEMA_SOURCE_DIR "/examples/cpp",
                                        "-B",
                                        build.string(),
                                        "-G",
                                        "Ninja",
                                        "-DCMAKE_MAKE_PROGRAM=" KINEMA_NINJA_COMMAND,
                                        "-DCMAKE_CXX_COMPILER=" KINEMA_CXX_COMPILER,
                                        "-DCMAKE_PREFIX_PATH=" + prefix.string(),
                                        "-DCMAKE_COMPILE_WARNING_AS_ERROR=ON"};
  if (!std::string(KINEMA_CXX_COMPILER_LAUNCHER).empty()) {
    configure.push_back("-DCMAKE_CXX_COMPILER_LAUNCHER=" KINEMA_CXX_COMPILER_LAUNCHER);
  }
  if (!std::string(KINEMA_EXAMPLE_LINK_FLAGS).empty()) {
    configure.push_back("-DCMAKE_EXE_LINKER_FLAGS=" KINEMA_EXAMPLE_LINK_FLAGS);
  }
  const Finished configured = RunToEnd(configure, 120s);
  ASSERT_EQ(configured.status, 0) << "configuring examples/cpp failed:\n" << configured.report;
  const double configure_s = SecondsSince(configure_start);
  // The installed package was used, and the msgs component looked for neither LibTorch nor
  // MuJoCo.
  std::ifstream cache_file(build / "CMakeCache.txt");
  const std::string cache((std::istreambuf_iterator<char>(cache_file)), {});
  EXPECT_TRUE(Contains(cache, "Kinema_DIR:PATH=" + (prefix / "lib/cmake/Kinema").string()))
      << configured.report;
  EXPECT_FALSE(Contains(cache, "Torch_DIR")) << configured.report;
  EXPECT_FALSE(Contains(cache, "mujoco_DIR")) << configured.report;

  const auto build_start = Clock::now();
  const Finished built = RunToEnd({KINEMA_CMAKE_COMMAND, "--build", build.string()}, 300s);
  ASSERT_EQ(built.status, 0) << "building examples/cpp failed:\n" << built.report;
  ASSERT_TRUE(fs::exists(build / "robot_frames")) << built.report;
  const double build_s = SecondsSince(build_start);
  std::printf("[ timing   ] cmake --install %.1f s, configure examples/cpp %.1f s, build %.1f s\n",
              install_s, configure_s, build_s);
  ::testing::Test::RecordProperty("install_configure_build_s",
                                  std::to_string(install_s + configure_s + build_s));
}

// (c, g) The shipped launch file with a random-weight model, its sockets in `run_dir`. Stopped
// with SIGTERM at the latest when it goes out of scope (no node outlives a failed test).
class Pipeline {
 public:
  explicit Pipeline(const fs::path& run_dir) : run_dir_(run_dir.string()) {}
  ~Pipeline() { Stop(); }

  // Writes the model, starts kinema_launch and waits for the generation and retarget nodes'
  // heartbeats; `frames` then receives robot/frame.
  void Start() {
    testing::ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", run_dir_ + "/m"});
    ASSERT_EQ(writer.Wait(60s), 0) << writer.stderr_text();
    launcher_.emplace(std::vector<std::string>{
        KINEMA_LAUNCH_BIN, KINEMA_SOURCE_DIR "/launch/pipeline.yaml", "--set",
        "run_dir=" + run_dir_, "--set", "model=" + run_dir_ + "/m/model.yaml"});
    frames_.emplace(
        context_, msgs::SubscriberOptions{{publisher("generation"), publisher("retarget")},
                                          {"generation/status", "retarget/status", "robot/frame"}});
    std::set<std::string> alive;
    const auto deadline = Clock::now() + 60s;
    while (alive.size() < 2 && Clock::now() < deadline) {
      launcher_->Drain();
      if (auto m = frames_->Receive(100ms); m && m->topic != "robot/frame") alive.insert(m->topic);
    }
    ASSERT_EQ(alive.size(), 2u) << "no heartbeat of generation and retarget:\n"
                                << launcher_->stderr_text();
  }

  // Waits until robot/frame carries the last frame of `stream`.
  bool WaitForEndOf(const std::string& stream, std::chrono::seconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      launcher_->Drain();
      std::optional<msgs::ReceivedMessage> m = frames_->Receive(50ms);
      if (!m || m->topic != "robot/frame") continue;
      const msgs::RobotFrame frame = msgs::DecodeRobotFrame(m->body);
      if (frame.stream == stream && frame.end_of_stream) return true;
    }
    return false;
  }

  // SIGTERM to the launcher; its exit status (0: every node stopped cleanly).
  int Stop() {
    if (!launcher_ || !launcher_->running()) return launcher_ ? launcher_->Wait(0ms) : -1;
    launcher_->Signal(SIGTERM);
    return launcher_->Wait(20s);
  }

  std::string command() const { return "ipc://" + run_dir_ + "/generation.cmd"; }
  std::string publisher(const std::string& node) const {
    return "ipc://" + run_dir_ + "/" + node + ".pub";
  }
  testing::ChildProcess* launcher() { return &*launcher_; }
  std::string log() const { return launcher_ ? launcher_->stderr_text() : ""; }

 private:
  std::string run_dir_;
  zmq::context_t context_{1};
  std::optional<testing::ChildProcess> launcher_;
  std::optional<msgs::Subscriber> frames_;
};

TEST(SdkTest, InstalledExampleAndPythonClientDriveThePipeline) {
  TemporaryFolder root("kinema_sdk_");
  ASSERT_NO_FATAL_FAILURE(InstallAndBuildExample(root.path() / "prefix", root.path() / "build"));
  const std::string robot_frames = (root.path() / "build" / "robot_frames").string();

  fs::create_directories(root.path() / "run");
  Pipeline pipeline(root.path() / "run");
  ASSERT_NO_FATAL_FAILURE(pipeline.Start());
  const auto run = [&](const std::vector<std::string>& argv) {
    return RunToEnd(argv, 90s, pipeline.launcher());
  };

  // (d) The C++ example: the reply, 10 frames of its stream, the stop.
  const Finished cpp = run({robot_frames, "--command", pipeline.command(), "--frames",
                            pipeline.publisher("retarget"), "--count", "10", "--stream", "cpp",
                            "--seed", "3", "--timeout", "30", "a person walks forward"});
  EXPECT_EQ(cpp.status, 0) << cpp.report << pipeline.log();
  EXPECT_TRUE(Contains(cpp.out, "start \"cpp\": accepted")) << cpp.report;
  EXPECT_EQ(LinesStartingWith(cpp.out, "cpp frame ").size(), 10u) << cpp.report;
  EXPECT_TRUE(Contains(cpp.out, "stop \"cpp\": accepted")) << cpp.report;
  ASSERT_TRUE(pipeline.WaitForEndOf("cpp", 30s)) << "the stop did not end stream cpp\n"
                                                 << pipeline.log();

  // (e) The Python client: echo robot/frame while a prompt of its own plays, then stop it.
  testing::ChildProcess echo({kPython, kClient, "echo", "robot/frame", "-n", "5", "--endpoint",
                              pipeline.publisher("retarget"), "--timeout", "30"});
  const Finished prompt =
      run({kPython, kClient, "prompt", "a person waves", "--command", pipeline.command(),
           "--stream", "py", "--seed", "4", "--max-duration", "3"});
  EXPECT_EQ(prompt.status, 0) << prompt.report << pipeline.log();
  EXPECT_TRUE(Contains(prompt.out, "start \"a person waves\" on stream \"py\": accepted"))
      << prompt.report;
  int echo_status = -1;
  for (const auto deadline = Clock::now() + 60s; echo_status == -1 && Clock::now() < deadline;) {
    pipeline.launcher()->Drain();
    echo_status = echo.Wait(50ms);
  }
  EXPECT_EQ(echo_status, 0) << echo.stdout_text() << echo.stderr_text();
  const std::vector<std::string> lines = LinesStartingWith(echo.stdout_text(), "{");
  EXPECT_EQ(lines.size(), 5u) << echo.stdout_text() << echo.stderr_text();
  for (const std::string& line : lines) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    ASSERT_TRUE(j.is_object()) << "not a JSON object: " << line;
    EXPECT_EQ(j.value("topic", ""), "robot/frame") << line;
    ASSERT_TRUE(j.contains("message") && j["message"].is_object()) << line;
    const nlohmann::json& m = j["message"];
    EXPECT_EQ(m.value("type", ""), "robot_frame") << line;
    EXPECT_EQ(m.value("v", 0), 1) << line;
    EXPECT_EQ(m.value("stream", ""), "py") << line;
    EXPECT_TRUE(m.contains("q") && m["q"].is_array() && !m["q"].empty()) << line;
  }
  const Finished stop =
      run({kPython, kClient, "stop", "--command", pipeline.command(), "--stream", "py"});
  EXPECT_EQ(stop.status, 0) << stop.report;
  EXPECT_TRUE(Contains(stop.out, "stop on stream \"py\": accepted")) << stop.report;

  // (f) A rejected command (an empty prompt): the node's reason and exit status 1 in both.
  const Finished cpp_rejected = run({robot_frames, "--command", pipeline.command(), "--frames",
                                     pipeline.publisher("retarget"), "--timeout", "30", ""});
  EXPECT_EQ(cpp_rejected.status, 1) << cpp_rejected.report;
  EXPECT_TRUE(Contains(cpp_rejected.err, "rejected: ")) << cpp_rejected.report;
  EXPECT_TRUE(Contains(cpp_rejected.err, "expected a prompt")) << cpp_rejected.report;
  const Finished py_rejected =
      run({kPython, kClient, "prompt", "", "--command", pipeline.command()});
  EXPECT_EQ(py_rejected.status, 1) << py_rejected.report;
  EXPECT_TRUE(Contains(py_rejected.err, "rejected: ")) << py_rejected.report;
  EXPECT_TRUE(Contains(py_rejected.err, "expected a prompt")) << py_rejected.report;

  // No reply (nothing serves this endpoint): exit status 1 with what was not answered.
  const std::string nobody = "ipc://" + (root.path() / "run" / "nobody.cmd").string();
  const Finished cpp_unanswered = run({robot_frames, "--command", nobody, "--frames",
                                       pipeline.publisher("retarget"), "--timeout", "1", "x"});
  EXPECT_EQ(cpp_unanswered.status, 1) << cpp_unanswered.report;
  EXPECT_TRUE(Contains(cpp_unanswered.err, "no reply to start")) << cpp_unanswered.report;
  const Finished py_unanswered =
      run({kPython, kClient, "prompt", "x", "--command", nobody, "--timeout", "1"});
  EXPECT_EQ(py_unanswered.status, 1) << py_unanswered.report;
  EXPECT_TRUE(Contains(py_unanswered.err, "no reply from")) << py_unanswered.report;

  // Bad command lines: exit status 2 and the usage.
  for (const std::vector<std::string>& argv :
       std::vector<std::vector<std::string>>{{robot_frames},
                                             {robot_frames, "--count", "0", "x"},
                                             {robot_frames, "--seed", "-1", "x"},
                                             {robot_frames, "--bogus", "1", "x"},
                                             {kPython, kClient, "prompt"},
                                             {kPython, kClient, "prompt", "x", "--seed", "-1"},
                                             {kPython, kClient, "echo"}}) {
    const Finished bad = run(argv);
    EXPECT_EQ(bad.status, 2) << bad.report;
    EXPECT_TRUE(Contains(bad.err, "usage:")) << bad.report;
  }

  // (g) Every node stops cleanly.
  EXPECT_EQ(pipeline.Stop(), 0) << pipeline.log();
}

// The Python client's commands are the bytes msgs::Encode writes (key order, integer widths,
// float32), for each action and the optional fields it sends.
TEST(SdkTest, PythonCommandsAreTheBytesMsgsEncodes) {
  std::vector<msgs::MotionCommand> commands(4);
  commands[0].stream = "demo";
  commands[0].text = "a person waves";
  commands[0].seed = 3;
  commands[0].max_duration = 5.5f;
  commands[1].stream = std::string(64, 's');  // a str8 (the longest stream id) and a uint16
  commands[1].text = std::string(40, 't');
  commands[1].seed = 300;
  commands[2].stream = "demo";
  commands[2].action = msgs::CommandAction::kAppend;
  commands[2].text = "then turns left";
  commands[2].max_duration = 0.1f;
  commands[3].stream = "demo";
  commands[3].action = msgs::CommandAction::kStop;
  const Finished python = RunPython(
      "print(k.encode_motion_command('demo', 'start', 'a person waves', 3, 5.5).hex())\n"
      "print(k.encode_motion_command('s' * 64, 'start', 't' * 40, seed=300).hex())\n"
      "print(k.encode_motion_command('demo', 'append', 'then turns left', "
      "max_duration=0.1).hex())\n"
      "print(k.encode_motion_command('demo', 'stop').hex())\n");
  ASSERT_EQ(python.status, 0) << python.report;
  std::string expected;
  for (const msgs::MotionCommand& command : commands) expected += Hex(msgs::Encode(command)) + "\n";
  EXPECT_EQ(python.out, expected);
}

// A reply decodes to the dict of its fields; a newer version is refused, naming both versions.
TEST(SdkTest, PythonDecodesRepliesAndRefusesNewerVersions) {
  const msgs::CommandReply reply{false, "the text has 5000 bytes", "demo", {}};
  const Finished python = RunPython(
      "r = k.decode_message(bytes.fromhex(sys.argv[1]), 'command_reply')\n"
      "print(r['type'], r['v'], r['accepted'], r['reason'], r['stream'], sep='|')\n"
      "try:\n"
      "    k.decode_message(k.msgpack.packb({'type': 'robot_frame', 'v': 2}))\n"
      "except k.KinemaDecodeError as e:\n"
      "    print(e)\n",
      {Hex(msgs::Encode(reply))});
  ASSERT_EQ(python.status, 0) << python.report;
  EXPECT_EQ(python.out,
            "command_reply|1|False|the text has 5000 bytes|demo\n"
            "robot_frame is version 2, but this client only supports up to version 1\n");
}

// A request that times out raises KinemaTimeout; the client's next request goes out on a new
// socket and gets its reply (the late reply to the first one is dropped with the old socket).
TEST(SdkTest, PythonClientRecoversFromATimeout) {
  zmq::context_t context(1);
  msgs::CommandServer server(context, "tcp://127.0.0.1:*");
  testing::ChildProcess python(
      {kPython, "-B", "-c",
       "import sys\nsys.path.insert(0, '" KINEMA_SOURCE_DIR "/examples/python')\n"
       "import kinema_client as k\n"
       "c = k.KinemaClient(sys.argv[1], timeout_s=0.3)\n"
       "try:\n    c.start('first')\nexcept k.KinemaTimeout as e:\n    print('timeout:', e)\n"
       "c.timeout_s = 30  # longer than the server takes to answer the first\n"
       "print(c.start('second')['reason'])\n",
       server.endpoint()});
  int served = 0;
  const auto answer = [&](std::string_view bytes) {
    const msgs::MotionCommand command = msgs::DecodeMotionCommand(bytes);
    if (served++ == 0) std::this_thread::sleep_for(1s);  // later than the client waits
    return msgs::Encode(msgs::CommandReply{true, "got " + command.text, command.stream, {}});
  };
  const auto error = [](const std::string& what) {
    return msgs::Encode(msgs::CommandReply{false, what, "", {}});
  };
  for (const auto deadline = Clock::now() + 30s; served < 2 && Clock::now() < deadline;) {
    server.ServeOne(50ms, answer, error);
  }
  EXPECT_EQ(python.Wait(30s), 0) << python.stderr_text();
  EXPECT_EQ(served, 2);
  EXPECT_TRUE(Contains(python.stdout_text(),
                       "timeout: no reply from " + server.endpoint() + " within 0.3 s"))
      << python.stdout_text() << python.stderr_text();
  EXPECT_TRUE(Contains(python.stdout_text(), "\ngot second\n")) << python.stdout_text();
}

}  // namespace
}  // namespace kinema
