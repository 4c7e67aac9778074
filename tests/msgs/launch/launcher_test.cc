// The launcher: launch files read and checked in-process; kinema_launch run as a real process
// on shell programs and a real kinema binary (kinema_topic), killed, restarted and stopped.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "msgs/launch/supervisor.h"
#include "tests/support/child_process.h"
#include "tests/support/temp_dir.h"

namespace kinema::msgs {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// A temporary folder of this test's, removed at its end.
class TempDir : public testing::TempDir {
 public:
  TempDir() : testing::TempDir("kinema_launch") {}
};

std::string BinDir() { return fs::path(KINEMA_LAUNCH_BIN).parent_path().string(); }

// The message of the ConfigError LoadLaunchFile throws for `yaml` (empty if none).
std::string LoadError(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  TempDir dir;
  const std::string path = dir.Write("bad.yaml", yaml);
  try {
    LoadLaunchFile(path, sets, BinDir());
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// The pid kinema_launch reported for the latest start of `node`, or -1.
pid_t StartedPid(const std::string& log, const std::string& node) {
  const std::string marker = "started " + node + " (pid ";
  const size_t at = log.rfind(marker);
  if (at == std::string::npos) return -1;
  return static_cast<pid_t>(std::atol(log.c_str() + at + marker.size()));
}

TEST(LaunchFileTest, SubstitutesVariablesAndOverrides) {
  TempDir dir;
  const std::string path = dir.Write("ok.yaml", R"(
variables:
  run_dir: /tmp/a
  socket: ipc://${run_dir}/x.pub
nodes:
  echo:
    executable: /bin/echo
    args: ["${socket}", "${launch_dir}"]
    restart: on-failure
    max_restarts: 5
    restart_delay_s: 0.1
    stable_after_s: 30
)");
  const LaunchFile file = LoadLaunchFile(path, {"run_dir=/tmp/b"}, BinDir());
  ASSERT_EQ(file.nodes.size(), 1u);
  const LaunchNode& node = file.nodes[0];
  EXPECT_EQ(node.executable, "/bin/echo");
  // The override reaches the variables built from it.
  EXPECT_EQ(node.args, (std::vector<std::string>{"ipc:///tmp/b/x.pub", dir.path()}));
  EXPECT_EQ(node.restart.policy, RestartPolicy::kOnFailure);
  EXPECT_EQ(node.restart.max_restarts, 5);
  EXPECT_DOUBLE_EQ(node.restart.delay_s, 0.1);
  EXPECT_DOUBLE_EQ(node.restart.stable_after_s, 30);
}

TEST(LaunchFileTest, ANodeThatIsNotEnabledIsLeftOut) {
  TempDir dir;
  const std::string path = dir.Write("web.yaml", R"(
variables:
  web: "false"
nodes:
  a:
    executable: /bin/true
  web:
    executable: /bin/echo
    enabled: "${web}"
)");
  const LaunchFile off = LoadLaunchFile(path, {}, BinDir());
  ASSERT_EQ(off.nodes.size(), 1u);
  EXPECT_EQ(off.nodes[0].name, "a");
  const LaunchFile on = LoadLaunchFile(path, {"web=true"}, BinDir());
  ASSERT_EQ(on.nodes.size(), 2u);
  EXPECT_EQ(on.nodes[1].name, "web");
  EXPECT_NE(LoadError("nodes:\n  a:\n    executable: /bin/true\n    enabled: maybe\n")
                .find("nodes.a.enabled: expected true or false, found \"maybe\""),
            std::string::npos);
}

TEST(LaunchFileTest, BareNamesAreFoundBesideTheLauncherFirst) {
  const std::string yaml = "nodes:\n  t:\n    executable: kinema_topic\n";
  TempDir dir;
  const LaunchFile file = LoadLaunchFile(dir.Write("f.yaml", yaml), {}, BinDir());
  EXPECT_EQ(file.nodes[0].executable, BinDir() + "/kinema_topic");
}

TEST(LaunchFileTest, TheShippedPipelineNamesItsNodes) {
  // Only the key checks: the node binaries may not be built in this test's build.
  const Config config = Config::Load(std::string(KINEMA_SOURCE_DIR) + "/launch/pipeline.yaml", {});
  EXPECT_EQ(config.Keys("nodes"),
            (std::vector<std::string>{"generation", "retarget", "sim", "web"}));
  EXPECT_EQ(config.GetString("variables.web"), "false");  // the console only when asked for
}

TEST(LaunchFileTest, BadFilesNameTheKey) {
  EXPECT_NE(
      LoadError("nodes:\n  a:\n    executable: /bin/true\n    restrat: never\n").find("restrat"),
      std::string::npos);
  EXPECT_NE(LoadError("nodez: {}\n").find("nodez"), std::string::npos);
  EXPECT_NE(LoadError("nodes:\n  a:\n    args: [x]\n").find("nodes.a: missing key \"executable\""),
            std::string::npos);
  const std::string missing = LoadError("nodes:\n  a:\n    executable: no_such_program_xyz\n");
  EXPECT_NE(missing.find("nodes.a.executable: executable \"no_such_program_xyz\" not found"),
            std::string::npos)
      << missing;
  EXPECT_NE(LoadError("nodes:\n  a:\n    executable: ./nope.sh\n").find("nodes.a.executable"),
            std::string::npos);
  const std::string variable =
      LoadError("nodes:\n  a:\n    executable: /bin/echo\n    args: [\"${dir}\"]\n");
  EXPECT_NE(variable.find("nodes.a.args: unknown variable \"${dir}\""), std::string::npos)
      << variable;
  EXPECT_NE(LoadError("nodes:\n  a:\n    executable: /bin/true\n    restart: always\n")
                .find("nodes.a.restart: expected never or on-failure, found \"always\""),
            std::string::npos);
  EXPECT_NE(LoadError("nodes:\n  a:\n    executable: /bin/true\n    max_restarts: -1\n")
                .find("nodes.a.max_restarts"),
            std::string::npos);
  EXPECT_NE(LoadError("nodes:\n  A.b:\n    executable: /bin/true\n").find("node name"),
            std::string::npos);
  EXPECT_NE(LoadError("variables:\n  x: 1\n").find("no nodes"), std::string::npos);
  EXPECT_NE(LoadError("variables:\n  x: 1\nnodes:\n  a:\n    executable: /bin/true\n", {"y=2"})
                .find("declares no variable \"y\" (variables: x)"),
            std::string::npos);
}

TEST(LaunchFileTest, OnlyKeepsOneNodeAndNamesTheOthers) {
  TempDir dir;
  const std::string path = dir.Write(
      "two.yaml", "nodes:\n  a:\n    executable: /bin/true\n  b:\n    executable: /bin/true\n");
  LaunchFile file = LoadLaunchFile(path, {}, BinDir());
  KeepOnlyNode(&file, "b");
  ASSERT_EQ(file.nodes.size(), 1u);
  EXPECT_EQ(file.nodes[0].name, "b");
  LaunchFile again = LoadLaunchFile(path, {}, BinDir());
  try {
    KeepOnlyNode(&again, "c");
    FAIL() << "no error for an unknown node";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("(nodes: a, b)"), std::string::npos) << e.what();
  }
}

TEST(LauncherTest, PrefixesEachLineAndExitsZeroWhenAllFinish) {
  TempDir dir;
  const std::string path = dir.Write("f.yaml", R"(
nodes:
  alpha:
    executable: /bin/sh
    args: [-c, "echo one; printf 'two\nthree'; echo oops >&2"]
  beta:
    executable: /bin/sh
    args: [-c, "echo four"]
)");
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, path});
  ASSERT_EQ(launcher.Wait(10s), 0) << launcher.stderr_text();
  const std::string& out = launcher.stdout_text();
  EXPECT_NE(out.find("[alpha] one\n"), std::string::npos) << out;
  EXPECT_NE(out.find("[alpha] two\n"), std::string::npos) << out;
  EXPECT_NE(out.find("[alpha] three\n"), std::string::npos) << out;  // no newline: flushed at exit
  EXPECT_NE(out.find("[beta] four\n"), std::string::npos) << out;
  EXPECT_EQ(out.find("oops"), std::string::npos) << "stderr lines stay on stderr";
  EXPECT_NE(launcher.stderr_text().find("[alpha] oops\n"), std::string::npos);
  EXPECT_NE(launcher.stderr_text().find("summary: alpha: finished (exit 0), restarts 0"),
            std::string::npos);
}

TEST(LauncherTest, RestartsANodeKilledWithSigkillAndCountsIt) {
  TempDir dir;
  const std::string path = dir.Write("f.yaml", R"(
nodes:
  worker:
    executable: /bin/sh
    args: [-c, "echo ready; exec sleep 30"]
    restart: on-failure
    max_restarts: 2
    restart_delay_s: 0.1
)");
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, path});
  ASSERT_TRUE(launcher.WaitForOutput("[worker] ready", 5s)) << launcher.stderr_text();
  const pid_t first = StartedPid(launcher.stderr_text(), "worker");
  ASSERT_GT(first, 0) << launcher.stderr_text();
  ASSERT_EQ(kill(first, SIGKILL), 0);
  ASSERT_TRUE(launcher.WaitForStderr("restart 1 of 2", 5s)) << launcher.stderr_text();
  ASSERT_TRUE(launcher.WaitForStderr("started worker", 5s));
  // Wait for the second start, then its output.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (StartedPid(launcher.stderr_text(), "worker") == first &&
         std::chrono::steady_clock::now() < deadline) {
    launcher.WaitForStderr("\n\n", 20ms);  // just drains for a moment
  }
  EXPECT_NE(StartedPid(launcher.stderr_text(), "worker"), first);
  launcher.Signal(SIGTERM);
  EXPECT_EQ(launcher.Wait(10s), 0) << launcher.stderr_text();
  EXPECT_NE(launcher.stderr_text().find("worker crashed (killed by signal 9"), std::string::npos);
  EXPECT_NE(launcher.stderr_text().find("summary: worker: stopped"), std::string::npos);
  EXPECT_NE(launcher.stderr_text().find("restarts 1"), std::string::npos);
}

TEST(LauncherTest, StopsARealKinemaNodeCleanlyOnSigterm) {
  TempDir dir;
  const std::string path = dir.Write("f.yaml", R"(
variables:
  run_dir: /nonexistent
nodes:
  echo:
    executable: kinema_topic
    args: [echo, sim/report, -e, "ipc://${run_dir}/sim.pub"]
)");
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, path, "--set", "run_dir=" + dir.path()});
  ASSERT_TRUE(launcher.WaitForStderr("started echo", 5s)) << launcher.stderr_text();
  std::this_thread::sleep_for(300ms);  // let it get to its loop (a stop earlier is fine too)
  launcher.Signal(SIGTERM);
  EXPECT_EQ(launcher.Wait(10s), 0) << launcher.stderr_text();
  EXPECT_NE(launcher.stderr_text().find("SIGTERM: stopping all nodes"), std::string::npos);
  EXPECT_NE(launcher.stderr_text().find("summary: echo: stopped"), std::string::npos)
      << launcher.stderr_text();
}

TEST(LauncherTest, KillsANodeThatIgnoresSigtermAfterTheTimeout) {
  TempDir dir;
  const std::string path = dir.Write("f.yaml", R"(
stop_timeout_s: 0.3
nodes:
  stubborn:
    executable: /bin/sh
    args: [-c, "trap '' TERM; echo ready; while true; do sleep 0.05; done"]
)");
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, path});
  ASSERT_TRUE(launcher.WaitForOutput("[stubborn] ready", 5s)) << launcher.stderr_text();
  const auto start = std::chrono::steady_clock::now();
  launcher.Signal(SIGINT);
  EXPECT_EQ(launcher.Wait(10s), 1) << launcher.stderr_text();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  EXPECT_NE(launcher.stderr_text().find("SIGINT: stopping all nodes"), std::string::npos);
  EXPECT_NE(launcher.stderr_text().find("stubborn still running 0.3 s after SIGTERM: SIGKILL"),
            std::string::npos)
      << launcher.stderr_text();
}

TEST(LauncherTest, ANodeThatFailsWithoutRestartsStopsTheOthers) {
  TempDir dir;
  const std::string path = dir.Write("f.yaml", R"(
nodes:
  steady:
    executable: /bin/sh
    args: [-c, "exec sleep 30"]
  broken:
    executable: /bin/sh
    args: [-c, "exit 4"]
    restart: on-failure
    max_restarts: 1
    restart_delay_s: 0
)");
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, path});
  EXPECT_EQ(launcher.Wait(10s), 1) << launcher.stderr_text();
  const std::string& log = launcher.stderr_text();
  EXPECT_NE(
      log.find("broken failed (exit 4); no restarts left (1 used, each run shorter than 10 s)"),
      std::string::npos)
      << log;
  EXPECT_NE(log.find("summary: steady: stopped"), std::string::npos) << log;
  EXPECT_NE(log.find("summary: broken: FAILED (exit 4), restarts 1"), std::string::npos) << log;
}

TEST(LauncherTest, ANodeThatRanStablyIsRestartedAgainWithTheFirstDelay) {
  TempDir dir;
  // Each run lasts 0.4 s, longer than stable_after_s: every crash is a first one, so one restart
  // allowed in a row is enough for many, each after restart_delay_s (no doubling).
  const std::string path = dir.Write("f.yaml", R"(
nodes:
  flaky:
    executable: /bin/sh
    args: [-c, "sleep 0.4; exit 3"]
    restart: on-failure
    max_restarts: 1
    restart_delay_s: 0.1
    max_restart_delay_s: 10
    stable_after_s: 0.2
)");
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, path});
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  size_t restarts = 0;
  while (restarts < 3 && std::chrono::steady_clock::now() < deadline) {
    launcher.WaitForStderr("\n\n", 50ms);  // just drains for a moment
    const std::string& log = launcher.stderr_text();
    restarts = 0;
    for (size_t at = log.find("restart 1 of 1 in 0.10 s"); at != std::string::npos;
         at = log.find("restart 1 of 1 in 0.10 s", at + 1)) {
      ++restarts;
    }
  }
  EXPECT_EQ(restarts, 3u) << launcher.stderr_text();
  launcher.Signal(SIGTERM);
  EXPECT_EQ(launcher.Wait(10s), 0) << launcher.stderr_text();
  EXPECT_EQ(launcher.stderr_text().find("no restarts left"), std::string::npos)
      << launcher.stderr_text();
}

TEST(LauncherTest, OnlyRunsOneNodeAndItsPrepareCommand) {
  TempDir dir;
  const std::string path = dir.Write("f.yaml", R"(
nodes:
  a:
    executable: /bin/sh
    args: [-c, "echo a-ran"]
  b:
    executable: /bin/sh
    prepare: [/bin/sh, -c, "echo prepared > ${launch_dir}/flag"]
    args: [-c, "cat ${launch_dir}/flag"]
)");
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, path, "--only", "b"});
  EXPECT_EQ(launcher.Wait(10s), 0) << launcher.stderr_text();
  EXPECT_NE(launcher.stdout_text().find("[b] prepared"), std::string::npos)
      << launcher.stdout_text();
  EXPECT_EQ(launcher.stdout_text().find("a-ran"), std::string::npos);
}

TEST(LauncherTest, BadLaunchFilesExitTwoNamingTheProblem) {
  TempDir dir;
  const std::string path = dir.Write("f.yaml", "nodes:\n  a:\n    executable: kinema_nope\n");
  testing::ChildProcess launcher({KINEMA_LAUNCH_BIN, path});
  EXPECT_EQ(launcher.Wait(10s), 2);
  EXPECT_NE(launcher.stderr_text().find("kinema_launch: error: " + path +
                                        ": nodes.a.executable: executable \"kinema_nope\""),
            std::string::npos)
      << launcher.stderr_text();
  testing::ChildProcess missing({KINEMA_LAUNCH_BIN, dir.path() + "/absent.yaml"});
  EXPECT_EQ(missing.Wait(10s), 2);
  EXPECT_NE(missing.stderr_text().find("absent.yaml: no such launch file"), std::string::npos)
      << missing.stderr_text();
}

}  // namespace
}  // namespace kinema::msgs
