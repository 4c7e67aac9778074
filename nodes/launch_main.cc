// kinema_launch: starts the nodes of a launch file, prefixes their output, restarts crashed
// ones per policy, stops them all on Ctrl-C (msgs/launch/supervisor.h, launch/README.md).
//
//   kinema_launch launch/pipeline.yaml [--set NAME=VALUE]... [--only NODE] [--print]
//
// Exit status: 0 all nodes finished or stopped cleanly, 1 a node failed or another launcher
// runs a node of the file in the same run directory (msgs/launch/run_dir_lock.h), 2 a bad
// command line or launch file.
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "msgs/launch/run_dir_lock.h"
#include "msgs/launch/supervisor.h"
#include "msgs/runtime/logging.h"
#include "msgs/runtime/program.h"

int main(int argc, char** argv) {
  kinema::msgs::ShutdownSignal shutdown;  // first: blocks SIGINT/SIGTERM for its signalfd
  CLI::App app(
      "Runs the nodes of a launch file as child processes: each output line prefixed with\n"
      "\"[node] \", a crashed node restarted per its restart policy, all stopped on Ctrl-C\n"
      "(SIGTERM, then SIGKILL after stop_timeout_s). The file format: launch/README.md.");
  std::string path, only, log_level = "info";
  std::vector<std::string> sets;
  bool print = false;
  app.add_option("file", path, "launch file (YAML), e.g. launch/pipeline.yaml")->required();
  app.add_option("--set", sets, "override a variable of the file, e.g. --set run_dir=/tmp/k1")
      ->allow_extra_args(false);
  app.add_option("--only", only, "run only this node (its prepare command too)");
  app.add_flag("--print", print, "print each node's command line, resolved, and exit");
  app.add_option("--log-level", log_level, "the launcher's own messages: debug, info, warn")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app.footer(
      "Examples:\n  kinema_launch launch/pipeline.yaml\n"
      "  kinema_launch launch/pipeline.yaml --set run_dir=/tmp/kinema2 --only retarget\n"
      "Exit status: 0 clean, 1 a node failed (or needed SIGKILL) or another launcher runs it in\n"
      "the same run_dir, 2 bad command line or file.");
  return kinema::msgs::RunProgram("kinema_launch", app, argc, argv, [&] {
    using namespace kinema::msgs;  // NOLINT: a main
    const std::string bin_dir = std::filesystem::read_symlink("/proc/self/exe").parent_path();
    LaunchFile file = LoadLaunchFile(path, sets, bin_dir);  // throws ConfigError: status 2
    if (!only.empty()) KeepOnlyNode(&file, only);
    if (print) {
      for (const LaunchNode& node : file.nodes) {
        if (!node.prepare.empty()) {
          std::printf(
              "# %s, prepare:\n%s\n", node.name.c_str(),
              CommandLine(node.prepare[0], {node.prepare.begin() + 1, node.prepare.end()}).c_str());
        }
        std::printf("# %s:\n%s\n", node.name.c_str(),
                    CommandLine(node.executable, node.args).c_str());
      }
      return 0;
    }
    // Before any node starts: a second launcher on this run_dir ends here (status 1).
    const RunDirectoryLock claim(file);
    const auto log = MakeLogger("launch", log_level);
    if (!claim.run_dir().empty()) log->debug("run directory {} claimed", claim.run_dir());
    return RunLaunch(file, shutdown, *log, STDOUT_FILENO, STDERR_FILENO);
  });
}
