#include "msgs/runtime/heartbeat.h"

#include <unistd.h>

#include <stdexcept>

#include "msgs/topics.h"

namespace kinema::msgs {

void NodeHealth::RecordDecodeError(std::string_view topic, std::string_view what) {
  ++counters.decode_errors;
  ++counters.dropped;
  last_errors["decode"] = std::string(topic) + ": " + std::string(what);
}

void NodeHealth::RecordError(std::string_view kind, std::string_view what) {
  last_errors[std::string(kind)] = std::string(what);
}

Heartbeat::Heartbeat(std::string node, std::vector<std::string> topics, uint64_t incarnation,
                     std::chrono::milliseconds period)
    : start_(std::chrono::steady_clock::now()), last_(start_), period_(period) {
  status_.node = std::move(node);
  status_.incarnation = incarnation;
  status_.pid = static_cast<uint32_t>(::getpid());
  status_.topics = std::move(topics);
  status_.topics.push_back(StatusTopic(status_.node));
  for (size_t i = 0; i < status_.topics.size(); ++i) {
    for (size_t k = 0; k < i; ++k) {
      if (status_.topics[k] == status_.topics[i]) {
        throw std::invalid_argument("heartbeat of " + status_.node + ": topic \"" +
                                    status_.topics[i] +
                                    "\" listed twice (the status topic is added by the heartbeat)");
      }
    }
  }
}

bool Heartbeat::Due() const {
  return !sent_ || std::chrono::steady_clock::now() - last_ >= period_;
}

bool Heartbeat::MaybePublish(Publisher& publisher, NodeState state, const NodeHealth& health) {
  if (!Due()) return false;
  PublishNow(publisher, state, health);
  return true;
}

void Heartbeat::PublishNow(Publisher& publisher, NodeState state, const NodeHealth& health) {
  const auto now = std::chrono::steady_clock::now();
  status_.state = state;
  status_.uptime_s = std::chrono::duration<double>(now - start_).count();
  status_.t_wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  status_.counters = health.counters;
  status_.last_errors = health.last_errors;
  status_.endpoint = publisher.endpoint();
  publisher.Publish(StatusTopic(status_.node), Encode(status_));
  ++status_.seq;
  last_ = now;
  sent_ = true;
}

}  // namespace kinema::msgs
