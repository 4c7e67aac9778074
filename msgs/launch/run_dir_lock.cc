// RunDirectoryLock: one launcher per node and run directory (msgs/launch/run_dir_lock.h).
#include "msgs/launch/run_dir_lock.h"

#include <filesystem>
#include <stdexcept>

namespace kinema::msgs {

std::string NodeLaunchLockPath(const std::string& run_dir, const std::string& node) {
  return (std::filesystem::path(run_dir) / (node + ".launch.lock")).string();
}

RunDirectoryLock::RunDirectoryLock(const LaunchFile& file) {
  const auto found = file.variables.find("run_dir");
  if (found == file.variables.end() || found->second.empty()) return;
  const std::string& run_dir = found->second;
  std::error_code error;
  std::filesystem::create_directories(run_dir, error);
  if (error) {
    throw std::runtime_error("run directory " + run_dir + ": cannot create it: " + error.message());
  }
  for (const LaunchNode& node : file.nodes) {
    const std::string path = NodeLaunchLockPath(run_dir, node.name);
    std::optional<LockFile> lock;
    try {
      lock = LockFile::TryTake(path);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("run directory " + run_dir + ": " + e.what());
    }
    if (!lock) {
      throw std::runtime_error("run directory " + run_dir + ": node " + node.name +
                               " is already launched there by " +
                               LockFile::ReadHolder(path).Describe() +
                               "; stop that launcher or use another run directory (--set "
                               "run_dir=DIR)");
    }
    locks_.push_back(std::move(*lock));
  }
  run_dir_ = run_dir;
}

}  // namespace kinema::msgs
