// Clean shutdown on SIGINT/SIGTERM without a signal handler or global flag.
#pragma once

namespace kinema::msgs {

// SIGINT and SIGTERM as a file descriptor (signalfd), without a signal handler or global flag.
// The constructor blocks both signals in the calling thread; threads created afterwards inherit
// that, so construct it first thing in main. Not copyable.
class ShutdownSignal {
 public:
  ShutdownSignal();  // throws std::runtime_error if the signalfd cannot be created
  ~ShutdownSignal();
  ShutdownSignal(const ShutdownSignal&) = delete;
  ShutdownSignal& operator=(const ShutdownSignal&) = delete;

  // Readable when a signal is pending: add it to zmq::poll as {nullptr, fd(), ZMQ_POLLIN, 0}.
  int fd() const { return fd_; }
  // True once SIGINT or SIGTERM arrived (checks without blocking).
  bool Requested();
  // The signal that arrived (SIGINT or SIGTERM), 0 if none yet.
  int signal_number() const { return signal_; }

 private:
  int fd_ = -1;
  int signal_ = 0;
  void* previous_mask_ = nullptr;  // sigset_t, restored on destruction
};

}  // namespace kinema::msgs
