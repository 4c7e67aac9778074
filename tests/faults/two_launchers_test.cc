// Competing launchers and nodes: a second kinema_launch on a run directory in use, and a second
// node on an ipc endpoint in use, must stop at once naming the first one's pid, and must not
// take anything from it: the first goes on running and serving its sockets. Real processes
// throughout: kinema_launch, kinema_retarget (a real node that binds an ipc endpoint and sends
// heartbeats) and kinema_topic to check the sockets are still served.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/child_process.h"
#include "tests/support/temp_dir.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using testing::ChildProcess;

// A temporary folder of this test's, removed at its end.
class TempDir : public testing::TempDir {
 public:
  TempDir() : testing::TempDir("kinema_faults") {}
};

std::string FileText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// kinema_retarget's arguments with its publisher at ipc://<run_dir>/retarget.pub (its input:
// nobody publishes there; the node sends its heartbeats regardless).
std::vector<std::string> RetargetArgs(const std::string& run_dir) {
  const std::string pub = "node.pub_endpoint=ipc://" + run_dir + "/retarget.pub";
  const std::string inputs = "node.input_endpoints=[ipc://" + run_dir + "/generation.pub]";
  return {"--log-level", "warn", "--set", pub,
          "--set",       inputs, "--set", "node.heartbeat_period_s=0.2",
          "run"};
}

// A launch file of the retarget node and a kinema_topic that echoes its heartbeats, sockets in
// ${run_dir}.
const char kLaunchFile[] = R"(
variables:
  run_dir: /nonexistent
nodes:
  retarget:
    executable: kinema_retarget
    args: [--log-level, warn, --set, "node.pub_endpoint=ipc://${run_dir}/retarget.pub",
           --set, "node.input_endpoints=[ipc://${run_dir}/generation.pub]",
           --set, node.heartbeat_period_s=0.2, run]
  echo:
    executable: kinema_topic
    args: [echo, retarget/status, -e, "ipc://${run_dir}/retarget.pub"]
)";

// Whether the retarget node's socket in `run_dir` is served: kinema_topic receives a heartbeat.
// `why` gets what kinema_topic printed otherwise.
bool HeartbeatServed(const std::string& run_dir, std::string* why) {
  ChildProcess echo({KINEMA_TOPIC_BIN, "echo", "retarget/status", "-e",
                     "ipc://" + run_dir + "/retarget.pub", "-n", "1", "--timeout", "20"});
  const int status = echo.Wait(30s);
  *why = "status " + std::to_string(status) + ": " + echo.stdout_text() + echo.stderr_text();
  return status == 0 && echo.stdout_text().find("--- retarget/status") != std::string::npos;
}

// The pid kinema_launch reported for its start of `node`, or -1.
pid_t StartedPid(const std::string& log, const std::string& node) {
  const std::string marker = "started " + node + " (pid ";
  const size_t at = log.find(marker);
  if (at == std::string::npos) return -1;
  return static_cast<pid_t>(std::atol(log.c_str() + at + marker.size()));
}

bool Alive(pid_t pid) { return pid > 0 && kill(pid, 0) == 0; }

// Whether `process` has not ended (reaps it if it has).
bool StillRunning(ChildProcess& process) { return process.Wait(0ms) == -1; }

TEST(TwoLaunchersTest, ASecondLauncherOnARunDirectoryInUseExitsNamingTheFirst) {
  TempDir dir;
  const std::string file = dir.Write("f.yaml", kLaunchFile);
  const std::string run_dir = dir.path() + "/run";
  ChildProcess first({KINEMA_LAUNCH_BIN, file, "--set", "run_dir=" + run_dir});
  ASSERT_TRUE(first.WaitForStderr("started echo", 10s)) << first.stderr_text();
  // Running: its echo node hears its retarget node, and so does an outside kinema_topic.
  ASSERT_TRUE(first.WaitForOutput("[echo] --- retarget/status", 30s))
      << first.stdout_text() << first.stderr_text();
  std::string why;
  ASSERT_TRUE(HeartbeatServed(run_dir, &why)) << why;
  const pid_t node = StartedPid(first.stderr_text(), "retarget");
  ASSERT_TRUE(Alive(node));

  const auto start = std::chrono::steady_clock::now();
  ChildProcess second({KINEMA_LAUNCH_BIN, file, "--set", "run_dir=" + run_dir});
  EXPECT_EQ(second.Wait(10s), 1) << second.stderr_text();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  const std::string error = second.stderr_text();
  EXPECT_NE(error.find("kinema_launch: error: run directory " + run_dir +
                       ": node retarget is already launched there by pid " +
                       std::to_string(first.pid()) + " (kinema_launch)"),
            std::string::npos)
      << error;
  EXPECT_EQ(error.find("started"), std::string::npos) << error;  // no node of its own
  EXPECT_EQ(second.stdout_text(), "");

  // The first launcher, its node and its socket are untouched.
  EXPECT_TRUE(StillRunning(first));
  EXPECT_TRUE(Alive(node));
  EXPECT_EQ(StartedPid(first.stderr_text(), "retarget"), node);
  EXPECT_EQ(first.stderr_text().find("restart"), std::string::npos) << first.stderr_text();
  EXPECT_TRUE(HeartbeatServed(run_dir, &why)) << why;
  EXPECT_EQ(FileText(run_dir + "/retarget.pub.lock").rfind(std::to_string(node) + " ", 0), 0u);

  first.Signal(SIGTERM);
  EXPECT_EQ(first.Wait(15s), 0) << first.stderr_text();
  // Once the first is gone the run directory is free: its lock files do not block a new one.
  ChildProcess third({KINEMA_LAUNCH_BIN, file, "--set", "run_dir=" + run_dir});
  ASSERT_TRUE(third.WaitForOutput("[echo] --- retarget/status", 30s))
      << third.stdout_text() << third.stderr_text();
  third.Signal(SIGTERM);
  EXPECT_EQ(third.Wait(15s), 0) << third.stderr_text();
}

TEST(TwoLaunchersTest, LaunchersOfDifferentNodesShareARunDirectory) {
  TempDir dir;
  const std::string file = dir.Write("f.yaml", kLaunchFile);
  const std::string run_dir = dir.path() + "/run";
  // One node each, by hand in two terminals: the documented use of --only.
  ChildProcess retarget(
      {KINEMA_LAUNCH_BIN, file, "--set", "run_dir=" + run_dir, "--only", "retarget"});
  ASSERT_TRUE(retarget.WaitForStderr("started retarget", 10s)) << retarget.stderr_text();
  ChildProcess echo({KINEMA_LAUNCH_BIN, file, "--set", "run_dir=" + run_dir, "--only", "echo"});
  ASSERT_TRUE(echo.WaitForOutput("[echo] --- retarget/status", 30s))
      << echo.stdout_text() << echo.stderr_text();
  // The whole file again would run retarget twice: refused, naming the launcher that has it.
  ChildProcess all({KINEMA_LAUNCH_BIN, file, "--set", "run_dir=" + run_dir});
  EXPECT_EQ(all.Wait(10s), 1) << all.stderr_text();
  EXPECT_NE(all.stderr_text().find("node retarget is already launched there by pid " +
                                   std::to_string(retarget.pid())),
            std::string::npos)
      << all.stderr_text();
  EXPECT_TRUE(StillRunning(retarget));
  EXPECT_TRUE(StillRunning(echo));
  echo.Signal(SIGTERM);
  retarget.Signal(SIGTERM);
  EXPECT_EQ(echo.Wait(15s), 0) << echo.stderr_text();
  EXPECT_EQ(retarget.Wait(15s), 0) << retarget.stderr_text();
}

TEST(TwoNodesTest, ASecondNodeOnAnIpcEndpointInUseExitsNamingTheFirst) {
  TempDir dir;
  std::vector<std::string> argv = {KINEMA_RETARGET_BIN};
  const std::vector<std::string> args = RetargetArgs(dir.path());
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess first(argv);
  std::string why;
  ASSERT_TRUE(HeartbeatServed(dir.path(), &why)) << why << first.stderr_text();

  const auto start = std::chrono::steady_clock::now();
  ChildProcess second(argv);
  const int status = second.Wait(10s);
  EXPECT_NE(status, 0) << second.stderr_text();
  EXPECT_NE(status, -1) << "still running";
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  const std::string endpoint = "ipc://" + dir.path() + "/retarget.pub";
  EXPECT_NE(second.stderr_text().find(endpoint + " is in use by pid " +
                                      std::to_string(first.pid()) + " (kinema_retarget)"),
            std::string::npos)
      << second.stderr_text();

  // The first still runs and still serves its socket.
  EXPECT_TRUE(StillRunning(first));
  EXPECT_TRUE(HeartbeatServed(dir.path(), &why)) << why;
  first.Signal(SIGTERM);
  EXPECT_EQ(first.Wait(15s), 0) << first.stderr_text();
}

}  // namespace
}  // namespace kinema
