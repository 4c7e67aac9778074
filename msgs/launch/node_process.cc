#include "msgs/launch/node_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace kinema::msgs::launch {
namespace {

constexpr size_t kMaxLine = 64 * 1024;

void WriteAll(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the launcher's own output is gone; nothing better to do
    data += n;
    size -= static_cast<size_t>(n);
  }
}

// Reads everything available from a non-blocking pipe; returns false at EOF or on an error.
bool ReadAvailable(int fd, LinePrefixer& sink) {
  char buffer[4096];
  while (true) {
    const ssize_t n = read(fd, buffer, sizeof(buffer));
    if (n > 0) {
      sink.Feed(buffer, static_cast<size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK);
  }
}

}  // namespace

void LinePrefixer::Feed(const char* data, size_t size) {
  partial_.append(data, size);
  size_t start = 0;
  while (true) {
    const size_t newline = partial_.find('\n', start);
    if (newline == std::string::npos) break;
    WriteLine(partial_.substr(start, newline - start));
    start = newline + 1;
  }
  partial_.erase(0, start);
  while (partial_.size() >= kMaxLine) {
    WriteLine(partial_.substr(0, kMaxLine));
    partial_.erase(0, kMaxLine);
  }
}

void LinePrefixer::Flush() {
  if (partial_.empty()) return;
  WriteLine(partial_);
  partial_.clear();
}

void LinePrefixer::WriteLine(const std::string& line) {
  const std::string text = prefix_ + line + "\n";
  WriteAll(fd_, text.data(), text.size());  // one write per line: lines of nodes never interleave
}

std::string ExitStatus::Describe() const {
  if (!signaled) return "exit " + std::to_string(code);
  const char* name = strsignal(signal);
  return "killed by signal " + std::to_string(signal) + " (" + (name ? name : "?") + ")";
}

NodeProcess::NodeProcess(const std::vector<std::string>& argv) {
  if (argv.empty()) throw std::runtime_error("NodeProcess: empty argv");
  // Everything the child needs is built before fork: after it, only async-signal-safe calls.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string exec_failed = "kinema_launch: cannot execute " + argv[0] + ": ";
  const pid_t parent = getpid();

  int out[2], err[2];
  if (pipe2(out, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + strerror(errno));
  if (pipe2(err, O_CLOEXEC) != 0) {
    close(out[0]);
    close(out[1]);
    throw std::runtime_error(std::string("pipe: ") + strerror(errno));
  }
  pid_ = fork();
  if (pid_ < 0) {
    const int saved = errno;
    for (int fd : {out[0], out[1], err[0], err[1]}) close(fd);
    throw std::runtime_error("fork " + argv[0] + ": " + strerror(saved));
  }
  if (pid_ == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(1);  // the launcher died before prctl
    const int null_fd = open("/dev/null", O_RDONLY);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    dup2(out[1], STDOUT_FILENO);  // dup2 clears O_CLOEXEC on the copies
    dup2(err[1], STDERR_FILENO);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    signal(SIGPIPE, SIG_DFL);
    execv(args[0], args.data());
    const char* reason = strerror(errno);
    WriteAll(STDERR_FILENO, exec_failed.data(), exec_failed.size());
    WriteAll(STDERR_FILENO, reason, strlen(reason));
    WriteAll(STDERR_FILENO, "\n", 1);
    _exit(127);
  }
  setpgid(pid_, pid_);  // also from the parent: no race with a Signal() right after the fork
  close(out[1]);
  close(err[1]);
  out_fd_ = out[0];
  err_fd_ = err[0];
  fcntl(out_fd_, F_SETFL, O_NONBLOCK);
  fcntl(err_fd_, F_SETFL, O_NONBLOCK);
}

NodeProcess::NodeProcess(NodeProcess&& other) noexcept
    : pid_(other.pid_), out_fd_(other.out_fd_), err_fd_(other.err_fd_), reaped_(other.reaped_) {
  other.pid_ = -1;
  other.out_fd_ = -1;
  other.err_fd_ = -1;
  other.reaped_ = true;
}

NodeProcess::~NodeProcess() {
  if (pid_ > 0 && !reaped_) {
    kill(-pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  if (out_fd_ >= 0) close(out_fd_);
  if (err_fd_ >= 0) close(err_fd_);
}

void NodeProcess::Drain(LinePrefixer& out, LinePrefixer& err) {
  if (out_fd_ >= 0 && !ReadAvailable(out_fd_, out)) {
    close(out_fd_);
    out_fd_ = -1;
    out.Flush();
  }
  if (err_fd_ >= 0 && !ReadAvailable(err_fd_, err)) {
    close(err_fd_);
    err_fd_ = -1;
    err.Flush();
  }
}

std::optional<ExitStatus> NodeProcess::Poll() {
  if (reaped_) return std::nullopt;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r != pid_) return std::nullopt;
  reaped_ = true;
  ExitStatus result;
  result.signaled = WIFSIGNALED(status);
  result.code = WIFEXITED(status) ? WEXITSTATUS(status) : 0;
  result.signal = result.signaled ? WTERMSIG(status) : 0;
  return result;
}

void NodeProcess::Signal(int signal) const {
  if (pid_ > 0 && !reaped_) kill(-pid_, signal);
}

}  // namespace kinema::msgs::launch
