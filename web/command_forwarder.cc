#include "web/command_forwarder.h"

#include <optional>

#include "msgs/decode_error.h"
#include "msgs/transport.h"

namespace kinema::web {
namespace {

msgs::CommandReply Refusal(const msgs::MotionCommand& command, std::string reason) {
  msgs::CommandReply reply;
  reply.accepted = false;
  reply.stream = command.stream;
  reply.reason = std::move(reason);
  return reply;
}

}  // namespace

CommandForwarder::CommandForwarder(zmq::context_t& context, std::string endpoint,
                                   std::chrono::milliseconds timeout)
    : context_(context),
      endpoint_(std::move(endpoint)),
      timeout_(timeout),
      thread_([this] { Run(); }) {}

CommandForwarder::~CommandForwarder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void CommandForwarder::Submit(msgs::MotionCommand command, Done done) {
  bool stopping = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping = stopping_;
    if (!stopping && jobs_.size() < kMaxWaiting) {
      jobs_.push_back({std::move(command), std::move(done)});
      wake_.notify_one();
      return;
    }
  }
  done(Refusal(command, stopping ? "the console is stopping"
                                 : std::to_string(kMaxWaiting) +
                                       " commands are already waiting for the generation node"));
}

void CommandForwarder::Run() {
  // A bad endpoint must not end the process (an exception leaving this thread would): every
  // command is answered with why it was not sent.
  std::optional<msgs::CommandClient> client;
  std::string not_connected;
  try {
    client.emplace(context_, endpoint_);
  } catch (const std::exception& e) {
    not_connected = std::string("not sent: ") + e.what();
  }
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (stopping_) break;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    if (!client) {
      job.done(Refusal(job.command, not_connected));
      continue;
    }
    std::optional<std::string> answer;
    try {
      answer = client->Request(msgs::Encode(job.command), timeout_);
    } catch (const std::exception& e) {
      job.done(Refusal(job.command, std::string("not sent: ") + e.what()));
      continue;
    }
    if (!answer) {
      ++unanswered_;
      job.done(Refusal(job.command, "the generation node did not answer within " +
                                        std::to_string(timeout_.count()) + " ms (" + endpoint_ +
                                        "): is it running?"));
      continue;
    }
    ++forwarded_;
    try {
      job.done(msgs::DecodeCommandReply(*answer));
    } catch (const msgs::DecodeError& e) {
      job.done(Refusal(job.command,
                       std::string("the generation node's reply does not decode: ") + e.what()));
    }
  }
  std::deque<Job> left;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    left.swap(jobs_);
  }
  for (Job& job : left) job.done(Refusal(job.command, "the console is stopping"));
}

}  // namespace kinema::web
