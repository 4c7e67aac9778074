// A node's health counters and the 1 Hz NodeStatus heartbeat that reports them.
#pragma once

#include <chrono>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "msgs/node_status.h"
#include "msgs/transport.h"

namespace kinema::msgs {

// A node's counters and its last error of each kind, reported in NodeStatus.
struct NodeHealth {
  NodeCounters counters;
  std::map<std::string, std::string> last_errors;
  // Counts a message that failed to decode; keeps its reason under "decode".
  void RecordDecodeError(std::string_view topic, std::string_view what);
  void RecordError(std::string_view kind, std::string_view what);
};

// Publishes NodeStatus on "<node>/status" every `period`.
class Heartbeat {
 public:
  // `topics`: what the node publishes besides its status topic, each once; the status topic is
  // added here, so NodeStatus::topics lists every topic exactly once. Throws
  // std::invalid_argument if `topics` repeats a topic or holds the status topic. `incarnation`:
  // the node process's (NodeContext::incarnation), sent in every status.
  Heartbeat(std::string node, std::vector<std::string> topics, uint64_t incarnation,
            std::chrono::milliseconds period = std::chrono::milliseconds(1000));
  // The topics the status lists: `topics`, then "<node>/status".
  const std::vector<std::string>& topics() const { return status_.topics; }
  // Publishes if `period` has passed since the last heartbeat (or none was sent yet); returns
  // whether it did. Call it from the node loop at least every `period`.
  bool MaybePublish(Publisher& publisher, NodeState state, const NodeHealth& health);
  // Whether MaybePublish would publish now: for a node whose health is costly to gather.
  bool Due() const;
  // Publishes now (e.g. the final "stopping" status).
  void PublishNow(Publisher& publisher, NodeState state, const NodeHealth& health);
  // The status last published (the node's own view of itself, e.g. to show it elsewhere).
  const NodeStatus& status() const { return status_; }

 private:
  NodeStatus status_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_;
  std::chrono::milliseconds period_;
  bool sent_ = false;
};

}  // namespace kinema::msgs
