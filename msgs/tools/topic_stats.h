// Rate, jitter and loss statistics of one topic, as `kinema_topic hz` prints them.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "msgs/loss_tracker.h"
#include "msgs/wire/reader.h"

namespace kinema::msgs {

struct RateStats {
  uint64_t messages = 0;  // in the window
  double rate_hz = 0.0;   // (messages - 1) / (last - first receive time) in the window
  double mean_interval_ms = 0.0;
  double jitter_ms = 0.0;  // standard deviation of the intervals
  double min_interval_ms = 0.0;
  double max_interval_ms = 0.0;
  uint64_t lost = 0;          // since the start: sequence gaps, and frames missing in a stream
                              // across a publisher restart (msgs/loss_tracker.h)
  uint64_t out_of_order = 0;  // since the start: duplicates and old messages
  uint64_t restarts = 0;      // since the start: publisher restarts (a new incarnation)
  uint64_t total = 0;         // messages since the start
};

class RateMeter {
 public:
  // Statistics cover the last `window_ns` of receive times (loss counts cover everything).
  explicit RateMeter(int64_t window_ns = 5'000'000'000);

  // One received message: its receive time and, when it could be read, its envelope (seq,
  // publisher incarnation, stream position) counted in `source`'s sequence (the topic).
  void Add(int64_t receive_ns, const wire::Envelope* envelope, const std::string& source);
  // Statistics over the window ending at `now_ns`.
  RateStats Compute(int64_t now_ns);

 private:
  int64_t window_ns_;
  std::deque<int64_t> times_;
  LossTracker losses_;
  uint64_t total_ = 0;
};

}  // namespace kinema::msgs
