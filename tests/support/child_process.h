// Test support: run a program of ours as a child process, read its output, signal it.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

namespace kinema::testing {

class ChildProcess {
 public:
  // Starts `argv[0]` with the given arguments; stdout and stderr are captured.
  explicit ChildProcess(const std::vector<std::string>& argv) {
    int out[2], err[2];
    if (pipe(out) != 0 || pipe(err) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      dup2(err[1], STDERR_FILENO);
      close(out[0]);
      close(err[0]);
      // The test may have blocked SIGINT/SIGTERM; the child starts with a clean mask.
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    close(out[1]);
    close(err[1]);
    out_fd_ = out[0];
    err_fd_ = err[0];
    fcntl(out_fd_, F_SETFL, O_NONBLOCK);
    fcntl(err_fd_, F_SETFL, O_NONBLOCK);
  }
  ~ChildProcess() {
    if (running()) {
      kill(pid_, SIGKILL);
      Wait(std::chrono::seconds(5));
    }
    if (out_fd_ >= 0) close(out_fd_);
    if (err_fd_ >= 0) close(err_fd_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && !exited_; }
  void Signal(int signal) const {
    if (running()) kill(pid_, signal);
  }

  // Waits for the exit; returns the exit status (128 + signal if killed), or -1 on timeout.
  int Wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!exited_) {
      Drain();
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (std::chrono::steady_clock::now() >= deadline) return -1;
      pollfd fds[2] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}};
      poll(fds, 2, 10);
    }
    Drain();
    return status_;
  }

  // Reads what is available now; stdout() and stderr() accumulate.
  void Drain() {
    char buffer[4096];
    for (auto [fd, sink] : {std::pair{out_fd_, &out_}, std::pair{err_fd_, &err_}}) {
      ssize_t n;
      while ((n = read(fd, buffer, sizeof(buffer))) > 0) sink->append(buffer, n);
    }
  }
  // Waits until stdout contains `text` (or the timeout); returns whether it does.
  bool WaitForOutput(const std::string& text, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      Drain();
      if (out_.find(text) != std::string::npos) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      pollfd fd = {out_fd_, POLLIN, 0};
      poll(&fd, 1, 10);
    }
  }
  // Waits until stderr contains `text` (or the timeout); returns whether it does.
  bool WaitForStderr(const std::string& text, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      Drain();
      if (err_.find(text) != std::string::npos) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      pollfd fd = {err_fd_, POLLIN, 0};
      poll(&fd, 1, 10);
    }
  }
  const std::string& stdout_text() const { return out_; }
  const std::string& stderr_text() const { return err_; }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  bool exited_ = false;
  int status_ = -1;
  std::string out_;
  std::string err_;
};

}  // namespace kinema::testing
