// Launch files: which nodes the launcher starts, with which arguments, and what it does when
// one crashes.
//
// A launch file (launch/README.md, launch/pipeline.yaml) is YAML:
//
//   variables:                      # optional; "${name}" in any later string is replaced
//     run_dir: /tmp/kinema          # kinema_launch FILE --set run_dir=/tmp/other overrides it;
//                                   # where the launcher locks its nodes (run_dir_lock.h)
//   stop_timeout_s: 5               # SIGTERM, then SIGKILL after this long (default 5 s)
//   nodes:                          # started in file order, all at once
//     retarget:                     # the name: [a-z0-9_-]+, the prefix of its output lines
//       executable: kinema_retarget # a bare name is looked up beside kinema_launch, then PATH;
//                                   # a relative path is relative to the launch file's folder
//       args: [run]                 # optional
//       enabled: "${web}"           # optional: "true" (default) or "false", after substitution
//       prepare: [...]              # optional: a command run to completion before the first start
//       restart: on-failure         # never (default) | on-failure
//       max_restarts: 3             # restarts allowed over the whole run (default 3)
//       restart_delay_s: 0.5        # before the first restart; doubles per restart (default 0.5)
//       max_restart_delay_s: 5      # cap of that delay (default 5)
//
// Built-in variables: ${launch_dir} (the launch file's folder, absolute) and ${bin_dir} (the
// folder the kinema binaries are in: kinema_launch's own).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "msgs/runtime/config.h"

namespace kinema::msgs {

enum class RestartPolicy { kNever, kOnFailure };

struct RestartSettings {
  RestartPolicy policy = RestartPolicy::kNever;
  int max_restarts = 3;      // restarts allowed in a row, each run shorter than stable_after_s
  double delay_s = 0.5;      // before the first restart, s; doubles after each restart
  double max_delay_s = 5.0;  // cap of the restart delay, s
  // A run at least this long counts as healthy: a crash after it starts the count of restarts
  // and the delay afresh, so rare crashes over a long run are restarted quickly and forever.
  double stable_after_s = 10.0;
};

// One node of a launch file, with every ${variable} substituted.
struct LaunchNode {
  std::string name;                  // prefix of its output lines, key under "nodes"
  std::string executable;            // resolved path, executable when the file was loaded
  std::vector<std::string> args;     // argv[1..]
  std::vector<std::string> prepare;  // argv of a command run once before the first start, or empty
  RestartSettings restart;
};

struct LaunchFile {
  std::string path;                              // as given
  std::map<std::string, std::string> variables;  // resolved values, built-ins included
  std::vector<LaunchNode> nodes;                 // in file order
  double stop_timeout_s = 5.0;                   // SIGTERM -> SIGKILL grace period, s
};

// Reads and checks a launch file. `sets` are "name=value" overrides of declared variables;
// `bin_dir` is ${bin_dir} and the first place bare executable names are looked up. Throws
// ConfigError naming the file and key for: an unknown key, a wrong type, an unknown variable
// (in a string or in `sets`), a bad node name, an unknown restart policy, a negative number,
// an executable that cannot be found or is not executable, no nodes at all.
LaunchFile LoadLaunchFile(const std::string& path, const std::vector<std::string>& sets,
                          const std::string& bin_dir);

// Keeps only the node called `name` (kinema_launch --only). Throws ConfigError listing the
// node names when there is none of that name.
void KeepOnlyNode(LaunchFile* file, const std::string& name);

// The node's command line, shell-quoted, for printing (kinema_launch --print).
std::string CommandLine(const std::string& executable, const std::vector<std::string>& args);

}  // namespace kinema::msgs
