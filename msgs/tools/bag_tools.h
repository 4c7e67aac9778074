// The recording tools behind `kinema_bag` (record, play, info; a thin main in nodes/). They
// behave as the topic tools do (msgs/tools/topic_tools.h): each runs until done or `stop()`,
// writes its output to `out` and problems to `err`, and returns the exit status.
#pragma once

#include <ostream>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "msgs/tools/topic_tools.h"

namespace kinema::msgs {

struct RecordOptions {
  std::string path;
  std::vector<std::string> endpoints = DefaultToolEndpoints();
  std::vector<std::string> topics;  // topic prefixes; empty = everything
  double duration_s = 0.0;          // 0 = until stopped
  int64_t max_messages = -1;        // -1 = no limit
};
// Records every message received (reliable mode, large queue) until stopped.
int RunRecord(zmq::context_t& context, const RecordOptions& options, const StopRequested& stop,
              std::ostream& out, std::ostream& err);

struct PlayOptions {
  std::string path;
  std::string endpoint = "ipc:///tmp/kinema/play.pub";  // where to publish (bind)
  bool allow_remote = false;
  double rate = 1.0;                // time scale: 2 = twice as fast
  bool fast = false;                // as fast as possible (subscribers must keep up)
  bool loop = false;                // start over at the end
  std::vector<std::string> topics;  // topic prefixes to play; empty = all
  int wait_subscribers = 1;         // wait for this many subscriptions before playing
  double wait_timeout_s = 10.0;     // ...for at most this long (then fail)
};
// Publishes the recorded messages byte for byte with their original topics and timing.
int RunPlay(zmq::context_t& context, const PlayOptions& options, const StopRequested& stop,
            std::ostream& out, std::ostream& err);

// Prints a recording's summary: records, duration, topics with types and counts, damage.
int RunBagInfo(const std::string& path, std::ostream& out, std::ostream& err);

}  // namespace kinema::msgs
