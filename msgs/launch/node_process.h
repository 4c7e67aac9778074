// A child process of the launcher: fork/exec with its stdout and stderr on pipes, in its own
// process group, and a line prefixer for what it prints. Internal to msgs/launcher.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace kinema::msgs::launch {

// Writes complete lines to a file descriptor as "<prefix>line\n", keeping a partial last line
// until its newline arrives (or Flush). A line longer than 64 KiB is written in pieces.
class LinePrefixer {
 public:
  LinePrefixer(std::string prefix, int fd) : prefix_(std::move(prefix)), fd_(fd) {}
  void Feed(const char* data, size_t size);
  void Flush();  // writes the partial line, if any, with a newline

 private:
  void WriteLine(const std::string& line);
  std::string prefix_;
  int fd_;
  std::string partial_;
};

// How a process ended, from waitpid's status.
struct ExitStatus {
  int code = 0;    // exit code when !signaled
  int signal = 0;  // the signal that killed it when signaled
  bool signaled = false;
  bool success() const { return !signaled && code == 0; }
  std::string Describe() const;  // "exit 0", "exit 1", "killed by signal 9 (Killed)"
};

// A running child. Its stdin is /dev/null; it starts with an empty signal mask (the launcher
// blocks SIGINT/SIGTERM for its signalfd, and a mask survives exec); it is the leader of its
// own process group, so a terminal's Ctrl-C reaches the launcher only and the launcher
// decides how to stop it; and it gets SIGTERM if the launcher dies (PR_SET_PDEATHSIG).
// Move-only; the destructor kills and reaps a child still running.
class NodeProcess {
 public:
  // Starts argv[0] (a path) with argv[1..]. Throws std::runtime_error if pipe or fork fails; an
  // exec failure shows up as the child printing why on stderr and exiting with 127.
  explicit NodeProcess(const std::vector<std::string>& argv);
  ~NodeProcess();
  NodeProcess(NodeProcess&& other) noexcept;
  NodeProcess& operator=(NodeProcess&& other) = delete;
  NodeProcess(const NodeProcess&) = delete;
  NodeProcess& operator=(const NodeProcess&) = delete;

  pid_t pid() const { return pid_; }
  int stdout_fd() const { return out_fd_; }  // -1 once closed (EOF seen)
  int stderr_fd() const { return err_fd_; }
  // Reads what is available on both pipes into the prefixers (non-blocking); closes a pipe at
  // EOF.
  void Drain(LinePrefixer& out, LinePrefixer& err);
  // The exit status once the process has ended (reaps it), else nullopt. Never blocks.
  std::optional<ExitStatus> Poll();
  // Sends `signal` to the child's process group (the child and whatever it started).
  void Signal(int signal) const;

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  bool reaped_ = false;
};

}  // namespace kinema::msgs::launch
