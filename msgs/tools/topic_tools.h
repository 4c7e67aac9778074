// The topic tools behind `kinema_topic` (list, echo, hz; a thin main in nodes/).
//
// Each Run* function runs until it is done or `stop()` returns true (the mains pass the
// SIGINT/SIGTERM check), writes its normal output to `out` and problems to `err`, and returns
// the process exit status (0 success, 1 failure). Bad messages never stop a tool: they are
// reported and counted.
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <vector>
#include <zmq.hpp>

namespace kinema::msgs {

using StopRequested = std::function<bool()>;

// The publishers tools listen to by default: the three nodes' PUB endpoints (msgs/topics.h).
std::vector<std::string> DefaultToolEndpoints();

struct ListOptions {
  std::vector<std::string> endpoints = DefaultToolEndpoints();
  double duration_s = 2.0;  // how long to listen (heartbeats come at 1 Hz)
};
// Prints the topics seen: type, rate, and the publishing node and endpoint (from heartbeats).
int RunTopicList(zmq::context_t& context, const ListOptions& options, const StopRequested& stop,
                 std::ostream& out, std::ostream& err);

struct EchoOptions {
  std::string topic;  // exact topic name
  std::vector<std::string> endpoints = DefaultToolEndpoints();
  bool json = false;         // one JSON object per line instead of readable text
  int64_t count = -1;        // stop after this many messages; -1 = until stopped
  bool full_arrays = false;  // print every element of long arrays
  bool latest = false;       // real-time mode: skip to the newest message when behind
  double timeout_s = 0.0;    // give up after this long without a message; 0 = never
};
int RunTopicEcho(zmq::context_t& context, const EchoOptions& options, const StopRequested& stop,
                 std::ostream& out, std::ostream& err);

struct HzOptions {
  std::string topic;
  std::vector<std::string> endpoints = DefaultToolEndpoints();
  double window_s = 5.0;    // statistics window
  double duration_s = 0.0;  // stop after this long; 0 = until stopped
};
// Prints once a second: rate, mean interval, jitter, min/max interval, lost and reordered
// messages (from sequence numbers, per stream).
int RunTopicHz(zmq::context_t& context, const HzOptions& options, const StopRequested& stop,
               std::ostream& out, std::ostream& err);

}  // namespace kinema::msgs
