// The recording tools behind `kinema_bag` (record, play, info; a thin main in nodes/). They
// behave as the topic tools do (msgs/tools/topic_tools.h): each runs until done or `stop()`,
// writes its output to `out` and problems to `err`, and returns the exit status.
//
// The tools that read refuse a damaged recording (msgs/recording.h: records that were skipped)
// with status 1 and an error naming the file, where the damage is and how many bytes were
// skipped, unless told to `force`: then they read every intact record and warn.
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
  bool force = false;               // play a damaged recording's intact records
};
// Publishes the recorded messages byte for byte with their original topics and timing. A
// damaged recording is refused before anything is published unless `force`.
int RunPlay(zmq::context_t& context, const PlayOptions& options, const StopRequested& stop,
            std::ostream& out, std::ostream& err);

struct InfoOptions {
  std::string path;
  bool force = false;  // exit 0 for a damaged recording too
};
// Prints a recording's summary: intact records, duration, topics with types and counts, and the
// damage skipped. Exits 1 when there was damage, unless `force`.
int RunBagInfo(const InfoOptions& options, std::ostream& out, std::ostream& err);

}  // namespace kinema::msgs
