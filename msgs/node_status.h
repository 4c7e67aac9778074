// NodeStatus (every node, "<node>/status", 1 Hz heartbeat) and SimReport (sim/report).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace kinema::msgs {

enum class NodeState {
  kStarting,  // configuring, loading models, connecting
  kRunning,   // serving normally
  kDegraded,  // serving, but something is wrong (e.g. generation behind real time)
  kStopping,  // shutting down
  kError,     // not serving; errors say why
};

// "starting", "running", "degraded", "stopping", "error".
const char* NodeStateName(NodeState state);

struct NodeCounters {
  uint64_t received = 0;   // messages received (all topics it takes in)
  uint64_t published = 0;  // messages published on its topics, its status heartbeats not counted
  // Messages received or produced that were lost or rejected: lost on the way in (sequence
  // gaps), refused (undecodable, invalid, over a limit) or refused by the publisher. What a node
  // skips by design (frames generated ahead and not needed, superseded frames) is not dropped:
  // it has a counter of its own. A clean stream leaves it at 0. msgs/README.md has every node's.
  uint64_t dropped = 0;
  uint64_t decode_errors = 0;  // received messages that failed to decode (dropped too)
  // The node's own counters (e.g. the generation node's "underruns"), sent in the same wire
  // map as the four above; names must differ from theirs.
  std::map<std::string, uint64_t> extra;
};

struct NodeStatus {
  static constexpr char kType[] = "node_status";
  static constexpr uint64_t kVersion = 1;

  std::string node;  // node name, e.g. "generation"
  uint32_t pid = 0;  // process id
  NodeState state = NodeState::kStarting;
  double uptime_s = 0.0;  // seconds since the node started
  uint64_t seq = 0;       // heartbeat counter
  int64_t t_wall_ns = 0;  // ns since the Unix epoch
  NodeCounters counters;
  std::map<std::string, std::string> last_errors;  // error kind -> its last message
  std::string endpoint;                            // where the node publishes (PUB endpoint)
  std::vector<std::string> topics;                 // topics it publishes there
  uint64_t incarnation = 0;  // the process: random at its start (msgs/incarnation.h)
};

// Wire keys: type v node pid state uptime seq t_wall counters{received published dropped
// decode_errors} errors endpoint topics incarnation.
std::string Encode(const NodeStatus& status);
NodeStatus DecodeNodeStatus(std::string_view bytes);

// How a check of the verdict judges its metric (sim/report/report.h), so that a reader can set a
// metric against its threshold without the sim's configuration.
struct CheckRule {
  std::string metric;  // the metric it judges, a key of SimReport::metrics
  double threshold = 0.0;
  bool at_most = true;    // passes when metric <= threshold (false: metric >= threshold)
  bool advisory = false;  // reported, not part of the verdict
};

struct SimReport {
  static constexpr char kType[] = "sim_report";
  static constexpr uint64_t kVersion = 1;

  std::string stream;
  uint64_t seq = 0;
  int64_t t_wall_ns = 0;
  uint64_t frames = 0;  // frames covered by this report
  bool final = false;   // false: rolling (1 Hz) report; true: the stream's final report
  bool passed = false;  // every check passed
  std::map<std::string, double> metrics;  // name -> value, units in the name ("max_penetration_m")
  std::map<std::string, bool> checks;     // check name -> passed
  // check name -> its rule, for the checks that judge a metric against a threshold (empty from
  // senders older than this field).
  std::map<std::string, CheckRule> rules;
  // Final report: why the stream ended ("end of stream", "producer lost: ...", "shutdown").
  std::string end_reason;
  uint64_t incarnation = 0;  // the publishing process (msgs/incarnation.h)
};

// Wire keys: type v stream seq t_wall frames final passed metrics checks [end_reason]
// [thresholds threshold_metrics at_least advisory] incarnation. The rules travel as two maps keyed
// by check (thresholds: f64, threshold_metrics: str) and two lists of check names; a decoder
// rejects rules whose maps name different checks or whose lists name checks without a rule.
std::string Encode(const SimReport& report);
SimReport DecodeSimReport(std::string_view bytes);

}  // namespace kinema::msgs
