// The launcher's claim on its run directory: a second kinema_launch on the same run directory
// stops at once, before it starts any node, instead of starting nodes that would compete with
// the first launcher's for their sockets.
//
// The run directory is the launch file's variable `run_dir` (pipeline.yaml's nodes bind their
// ipc sockets there). The claim is one lock file per node, "<run_dir>/<node>.launch.lock"
// (msgs/lock_file.h: flock(2), holding the launcher's pid and program name, released when the
// launcher exits or dies), so `kinema_launch --only generation` and `--only retarget` in two
// terminals on one run directory still work, while a node launched twice does not. A launch
// file without `run_dir` is not claimed (its nodes' endpoints are still exclusive:
// msgs/endpoint_lock.h).
#pragma once

#include <string>
#include <vector>

#include "msgs/launch/launch_file.h"
#include "msgs/lock_file.h"

namespace kinema::msgs {

class RunDirectoryLock {
 public:
  // Creates the run directory and takes the lock of each node of `file`; does nothing when the
  // file declares no `run_dir` or an empty one. Throws std::runtime_error naming the run
  // directory, the node and the pid of the launcher that runs it there already, or the lock file
  // that cannot be created.
  explicit RunDirectoryLock(const LaunchFile& file);

  const std::string& run_dir() const { return run_dir_; }  // "" when nothing was claimed

 private:
  std::string run_dir_;
  std::vector<LockFile> locks_;
};

// The lock file of node `node` in `run_dir`.
std::string NodeLaunchLockPath(const std::string& run_dir, const std::string& node);

}  // namespace kinema::msgs
