// RunLaunch: start, watch, restart and stop the nodes of a launch file (msgs/launch/supervisor.h).
#include "msgs/launch/supervisor.h"

#include <poll.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <optional>

#include "msgs/launch/node_process.h"

namespace kinema::msgs {
namespace {

using Clock = std::chrono::steady_clock;
using launch::ExitStatus;
using launch::LinePrefixer;
using launch::NodeProcess;

// Where a node is in its life. kBackoff: crashed, waiting to be restarted.
enum class Phase { kRunning, kBackoff, kFinished, kFailed, kStopped };

struct NodeSlot {
  NodeSlot(const LaunchNode& launch_node, int out_fd, int err_fd)
      : node(&launch_node),
        out("[" + launch_node.name + "] ", out_fd),
        err("[" + launch_node.name + "] ", err_fd) {}
  const LaunchNode* node;
  LinePrefixer out;
  LinePrefixer err;
  std::optional<NodeProcess> process;
  Phase phase = Phase::kRunning;
  int restarts = 0;           // over the whole run, for the summary
  int restarts_in_a_row = 0;  // since the last run that lasted stable_after_s
  double next_delay_s = 0;
  Clock::time_point started_at;
  Clock::time_point restart_at;
  std::string outcome;  // for the summary: the last exit status
  bool killed = false;  // needed SIGKILL at stop
};

// Pipes of every live process, plus the signalfd first.
std::vector<pollfd> PollSet(const std::vector<NodeSlot>& slots, int signal_fd) {
  std::vector<pollfd> fds = {{signal_fd, POLLIN, 0}};
  for (const NodeSlot& slot : slots) {
    if (!slot.process) continue;
    for (int fd : {slot.process->stdout_fd(), slot.process->stderr_fd()}) {
      if (fd >= 0) fds.push_back({fd, POLLIN, 0});
    }
  }
  return fds;
}

void Wait(std::vector<NodeSlot>& slots, int signal_fd, std::chrono::milliseconds timeout) {
  std::vector<pollfd> fds = PollSet(slots, signal_fd);
  poll(fds.data(), fds.size(), static_cast<int>(timeout.count()));
  for (NodeSlot& slot : slots) {
    if (slot.process) slot.process->Drain(slot.out, slot.err);
  }
}

void Start(NodeSlot& slot, spdlog::logger& log) {
  std::vector<std::string> argv = {slot.node->executable};
  argv.insert(argv.end(), slot.node->args.begin(), slot.node->args.end());
  slot.process.emplace(argv);
  slot.phase = Phase::kRunning;
  slot.started_at = Clock::now();
  log.info("started {} (pid {}): {}", slot.node->name, slot.process->pid(),
           CommandLine(slot.node->executable, slot.node->args));
}

// Collects the rest of the output of an ended process and releases it.
void Release(NodeSlot& slot) {
  slot.process->Drain(slot.out, slot.err);
  slot.out.Flush();
  slot.err.Flush();
  slot.process.reset();
}

// Runs a node's prepare command to completion, its output prefixed like the node's. Returns
// whether it succeeded; false too when a stop was requested meanwhile (the command is stopped).
bool Prepare(NodeSlot& slot, ShutdownSignal& shutdown, double stop_timeout_s, spdlog::logger& log) {
  const std::vector<std::string>& argv = slot.node->prepare;
  log.info("preparing {}: {}", slot.node->name,
           CommandLine(argv[0], std::vector<std::string>(argv.begin() + 1, argv.end())));
  NodeProcess process(argv);
  std::optional<Clock::time_point> kill_at;
  while (true) {
    std::vector<pollfd> fds = {{shutdown.fd(), POLLIN, 0}};
    for (int fd : {process.stdout_fd(), process.stderr_fd()}) {
      if (fd >= 0) fds.push_back({fd, POLLIN, 0});
    }
    poll(fds.data(), fds.size(), 50);
    process.Drain(slot.out, slot.err);
    if (const std::optional<ExitStatus> status = process.Poll()) {
      process.Drain(slot.out, slot.err);
      slot.out.Flush();
      slot.err.Flush();
      if (status->success()) return true;
      log.error("prepare command of {} failed: {}", slot.node->name, status->Describe());
      return false;
    }
    if (!kill_at && shutdown.Requested()) {
      process.Signal(SIGTERM);
      kill_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(stop_timeout_s));
    }
    if (kill_at && Clock::now() >= *kill_at) process.Signal(SIGKILL);
  }
}

// Decides what happens after a node's process ended on its own.
void HandleExit(NodeSlot& slot, const ExitStatus& status, spdlog::logger& log) {
  Release(slot);
  slot.outcome = status.Describe();
  if (status.success()) {
    log.info("{} finished ({})", slot.node->name, slot.outcome);
    slot.phase = Phase::kFinished;
    return;
  }
  const RestartSettings& policy = slot.node->restart;
  const double ran_s = std::chrono::duration<double>(Clock::now() - slot.started_at).count();
  if (ran_s >= policy.stable_after_s) slot.restarts_in_a_row = 0;
  if (policy.policy == RestartPolicy::kOnFailure && slot.restarts_in_a_row < policy.max_restarts) {
    if (slot.restarts_in_a_row == 0) slot.next_delay_s = policy.delay_s;
    ++slot.restarts_in_a_row;
    ++slot.restarts;
    log.warn("{} crashed ({}) after {:.1f} s; restart {} of {} in {:.2f} s", slot.node->name,
             slot.outcome, ran_s, slot.restarts_in_a_row, policy.max_restarts, slot.next_delay_s);
    slot.phase = Phase::kBackoff;
    slot.restart_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(slot.next_delay_s));
    slot.next_delay_s = std::min(slot.next_delay_s * 2, policy.max_delay_s);
    return;
  }
  if (policy.policy == RestartPolicy::kNever) {
    log.error("{} failed ({}); restart policy: never", slot.node->name, slot.outcome);
  } else {
    log.error("{} failed ({}); no restarts left ({} used, each run shorter than {:g} s)",
              slot.node->name, slot.outcome, policy.max_restarts, policy.stable_after_s);
  }
  slot.phase = Phase::kFailed;
}

// SIGTERM to every live node, then SIGKILL to those still alive after the grace period.
void StopAll(std::vector<NodeSlot>& slots, double stop_timeout_s, spdlog::logger& log) {
  for (NodeSlot& slot : slots) {
    if (slot.phase == Phase::kBackoff) slot.phase = Phase::kStopped;
    if (!slot.process) continue;
    log.info("stopping {} (SIGTERM to pid {})", slot.node->name, slot.process->pid());
    slot.process->Signal(SIGTERM);
  }
  const Clock::time_point deadline =
      Clock::now() +
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(stop_timeout_s));
  bool killed = false;
  while (true) {
    bool any_alive = false;
    for (NodeSlot& slot : slots) {
      if (!slot.process) continue;
      if (const std::optional<ExitStatus> status = slot.process->Poll()) {
        Release(slot);
        slot.outcome = status->Describe();
        // A node that honours SIGTERM exits 0; dying of the SIGTERM itself is a clean stop too.
        const bool clean =
            !slot.killed && (status->success() || (status->signaled && status->signal == SIGTERM));
        slot.phase = clean ? Phase::kStopped : Phase::kFailed;
        if (!clean && !slot.killed) log.error("{} stopped with {}", slot.node->name, slot.outcome);
        continue;
      }
      any_alive = true;
    }
    if (!any_alive) return;
    if (!killed && Clock::now() >= deadline) {
      killed = true;
      for (NodeSlot& slot : slots) {
        if (!slot.process) continue;
        log.error("{} still running {:.1f} s after SIGTERM: SIGKILL", slot.node->name,
                  stop_timeout_s);
        slot.killed = true;
        slot.process->Signal(SIGKILL);
      }
    }
    // Not polling the signalfd: a second Ctrl-C would keep it readable; the stop is under way.
    Wait(slots, -1, std::chrono::milliseconds(20));
  }
}

const char* PhaseName(Phase phase) {
  switch (phase) {
    case Phase::kRunning:
      return "running";
    case Phase::kBackoff:
      return "waiting to restart";
    case Phase::kFinished:
      return "finished";
    case Phase::kFailed:
      return "FAILED";
    case Phase::kStopped:
      return "stopped";
  }
  return "?";
}

}  // namespace

int RunLaunch(const LaunchFile& file, ShutdownSignal& shutdown, spdlog::logger& log, int out_fd,
              int err_fd) {
  std::vector<NodeSlot> slots;
  slots.reserve(file.nodes.size());
  for (const LaunchNode& node : file.nodes) {
    slots.emplace_back(node, out_fd, err_fd);
  }

  bool prepared = true;
  for (NodeSlot& slot : slots) {
    if (slot.node->prepare.empty()) continue;
    if (!Prepare(slot, shutdown, file.stop_timeout_s, log)) {
      slot.phase = Phase::kFailed;
      slot.outcome = "prepare failed";
      prepared = false;
      break;
    }
  }
  if (prepared && !shutdown.Requested()) {
    for (NodeSlot& slot : slots) Start(slot, log);
  } else {
    for (NodeSlot& slot : slots) {
      if (slot.phase == Phase::kRunning) slot.phase = Phase::kStopped;
    }
  }

  while (true) {
    bool failed = false;
    bool active = false;
    for (NodeSlot& slot : slots) {
      if (slot.phase == Phase::kRunning && slot.process) {
        if (const std::optional<ExitStatus> status = slot.process->Poll()) {
          HandleExit(slot, *status, log);
        }
      }
      if (slot.phase == Phase::kBackoff && Clock::now() >= slot.restart_at) Start(slot, log);
      failed = failed || slot.phase == Phase::kFailed;
      active = active || slot.phase == Phase::kRunning || slot.phase == Phase::kBackoff;
    }
    if (!active) break;
    if (failed) {
      log.error("a node failed: stopping the others");
      StopAll(slots, file.stop_timeout_s, log);
      break;
    }
    if (shutdown.Requested()) {
      log.info("{}: stopping all nodes", shutdown.signal_number() == SIGINT ? "SIGINT" : "SIGTERM");
      StopAll(slots, file.stop_timeout_s, log);
      break;
    }
    Wait(slots, shutdown.fd(), std::chrono::milliseconds(50));
  }

  int status = 0;
  for (const NodeSlot& slot : slots) {
    log.info("summary: {}: {} ({}), restarts {}", slot.node->name, PhaseName(slot.phase),
             slot.outcome.empty() ? "not started" : slot.outcome, slot.restarts);
    if (slot.phase == Phase::kFailed) status = 1;
  }
  return status;
}

}  // namespace kinema::msgs
