// Sends the pages' commands to the generation node's command endpoint, one at a time, on a
// thread of its own (a request may wait for its reply up to the timeout; the topics must not).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "msgs/motion_command.h"

namespace kinema::web {

class CommandForwarder {
 public:
  // Called on the forwarder's thread with the answer: the node's reply, or one made here saying
  // why there is none (no answer within the timeout, a reply that does not decode, stopping).
  using Done = std::function<void(const msgs::CommandReply&)>;

  // `context` must outlive the forwarder.
  CommandForwarder(zmq::context_t& context, std::string endpoint,
                   std::chrono::milliseconds timeout);
  ~CommandForwarder();  // answers what still waits ("the console is stopping") and joins
  CommandForwarder(const CommandForwarder&) = delete;
  CommandForwarder& operator=(const CommandForwarder&) = delete;

  // Queues `command`. With kMaxWaiting commands already waiting it is answered at once.
  void Submit(msgs::MotionCommand command, Done done);

  uint64_t forwarded() const { return forwarded_; }    // sent and answered by the node
  uint64_t unanswered() const { return unanswered_; }  // no reply within the timeout

  static constexpr size_t kMaxWaiting = 64;

 private:
  struct Job {
    msgs::MotionCommand command;
    Done done;
  };
  void Run();

  zmq::context_t& context_;
  std::string endpoint_;
  std::chrono::milliseconds timeout_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job> jobs_;
  bool stopping_ = false;
  std::atomic<uint64_t> forwarded_{0}, unanswered_{0};
  std::thread thread_;  // last: starts after everything above exists
};

}  // namespace kinema::web
