// An exclusive lock on a file, held with flock(2) for the life of the object: what makes an ipc
// endpoint (msgs/endpoint_lock.h) or a launched node's run directory (msgs/launch/) one
// process's alone.
//
// The holder writes its pid and program name into the file ("1234 kinema_generation\n"), so a
// process that finds it locked can say who holds it. The kernel releases the lock when the
// holder closes the file or dies, so a lock file a dead process left behind is simply taken
// over. The file is never removed: removing it would let a third process lock a new file of the
// same name while the second still holds the old one. It is opened close-on-exec, so a program
// the holder starts does not inherit the lock.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>

#include "msgs/recording.h"

namespace kinema::msgs {

// Who holds a lock, as the holder wrote it into the lock file.
struct LockHolder {
  pid_t pid = 0;        // 0 when the file holds nothing readable
  std::string program;  // "" when unknown
  // "pid 1234 (kinema_generation)", "pid 1234", or "another process" when the pid is unknown.
  std::string Describe() const;
};

class LockFile {
 public:
  // Takes the lock of `path` (creating the file, mode 0644, if missing) and records this
  // process in it. Returns nullopt when another open file holds the lock (another process, or
  // another LockFile of this one). Throws std::runtime_error naming the path when the file
  // cannot be opened, locked or written.
  static std::optional<LockFile> TryTake(const std::string& path);

  // Who holds the lock of `path`, from what the holder wrote there. A holder that has just
  // taken the lock is given a moment to write its pid.
  static LockHolder ReadHolder(const std::string& path);

  LockFile(LockFile&&) = default;
  LockFile& operator=(LockFile&&) = default;

  const std::string& path() const { return path_; }

 private:
  LockFile(std::string path, UniqueFd fd) : path_(std::move(path)), fd_(std::move(fd)) {}

  std::string path_;
  UniqueFd fd_;  // closing it releases the lock
};

// The program name of process `pid`: the file name of /proc/<pid>/exe, else /proc/<pid>/comm
// (at most 15 characters); "" when neither can be read.
std::string ProgramName(pid_t pid);

}  // namespace kinema::msgs
