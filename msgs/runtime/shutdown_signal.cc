#include "msgs/runtime/shutdown_signal.h"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace kinema::msgs {

ShutdownSignal::ShutdownSignal() {
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGTERM);
  auto* previous = new sigset_t;
  if (pthread_sigmask(SIG_BLOCK, &mask, previous) != 0) {
    delete previous;
    throw std::runtime_error("cannot block SIGINT/SIGTERM");
  }
  previous_mask_ = previous;
  fd_ = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
  if (fd_ < 0) {
    pthread_sigmask(SIG_SETMASK, previous, nullptr);
    delete previous;
    previous_mask_ = nullptr;
    throw std::runtime_error(std::string("signalfd failed: ") + std::strerror(errno));
  }
}

ShutdownSignal::~ShutdownSignal() {
  if (fd_ >= 0) close(fd_);
  if (previous_mask_ != nullptr) {
    auto* previous = static_cast<sigset_t*>(previous_mask_);
    pthread_sigmask(SIG_SETMASK, previous, nullptr);
    delete previous;
  }
}

bool ShutdownSignal::Requested() {
  if (signal_ != 0) return true;
  signalfd_siginfo info;
  if (read(fd_, &info, sizeof(info)) == static_cast<ssize_t>(sizeof(info))) {
    signal_ = static_cast<int>(info.ssi_signo);
  }
  return signal_ != 0;
}

}  // namespace kinema::msgs
