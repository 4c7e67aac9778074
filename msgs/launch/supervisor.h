// The launcher behind kinema_launch: starts a launch file's nodes as child processes, prefixes
// every line they print with the node's name, restarts a node that crashes (per its policy), and
// stops them all cleanly on SIGINT/SIGTERM.
//
// The launcher is single-threaded; it uses no ZeroMQ and no global state (signals come from a
// msgs::ShutdownSignal, i.e. a signalfd).
#pragma once

#include <spdlog/logger.h>

#include "msgs/launch/launch_file.h"
#include "msgs/runtime/shutdown_signal.h"

namespace kinema::msgs {

// Runs the nodes of `file` until all have ended or `shutdown` fires, then stops the rest:
// SIGTERM to each node's process group, up to file.stop_timeout_s, then SIGKILL.
//
// Each line a node prints on stdout goes to `out_fd` as "[name] line", stderr lines to `err_fd`.
// The launcher's own messages (start with pid, exit, restart n of max, stop, summary) go to
// `log`. A node exiting with status 0 is finished and not restarted. A node exiting otherwise
// (non-zero status, killed by a signal) is restarted if its policy allows and restarts are left;
// if not, it has failed and the launcher stops the others.
//
// Returns 0 when every node finished or stopped cleanly, 1 when a prepare command or a node
// failed, or a node had to be killed with SIGKILL at stop. Throws std::runtime_error when a
// process cannot be created at all (pipe/fork failure).
int RunLaunch(const LaunchFile& file, ShutdownSignal& shutdown, spdlog::logger& log, int out_fd,
              int err_fd);

}  // namespace kinema::msgs
