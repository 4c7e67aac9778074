#include "msgs/tools/topic_stats.h"

#include <algorithm>
#include <cmath>

namespace kinema::msgs {

RateMeter::RateMeter(int64_t window_ns) : window_ns_(window_ns) {}

void RateMeter::Add(int64_t receive_ns, const wire::Envelope* envelope, const std::string& source) {
  times_.push_back(receive_ns);
  ++total_;
  if (envelope == nullptr || !envelope->seq) return;
  if (envelope->frame && !envelope->stream.empty()) {
    const LossTracker::StreamPosition position{envelope->stream, *envelope->frame,
                                               envelope->end_of_stream};
    losses_.Observe(source, envelope->incarnation, *envelope->seq, &position);
  } else {
    losses_.Observe(source, envelope->incarnation, *envelope->seq);
  }
}

RateStats RateMeter::Compute(int64_t now_ns) {
  while (!times_.empty() && times_.front() < now_ns - window_ns_) times_.pop_front();
  RateStats stats;
  stats.messages = times_.size();
  stats.lost = losses_.lost();
  stats.out_of_order = losses_.out_of_order();
  stats.restarts = losses_.restarts();
  stats.total = total_;
  if (times_.size() < 2) return stats;
  double sum = 0.0, sum_sq = 0.0;
  double lo = INFINITY, hi = 0.0;
  for (size_t i = 1; i < times_.size(); ++i) {
    const double interval = static_cast<double>(times_[i] - times_[i - 1]) / 1e6;
    sum += interval;
    sum_sq += interval * interval;
    lo = std::min(lo, interval);
    hi = std::max(hi, interval);
  }
  const double n = static_cast<double>(times_.size() - 1);
  stats.mean_interval_ms = sum / n;
  stats.jitter_ms =
      std::sqrt(std::max(0.0, sum_sq / n - stats.mean_interval_ms * stats.mean_interval_ms));
  stats.min_interval_ms = lo;
  stats.max_interval_ms = hi;
  stats.rate_hz = stats.mean_interval_ms > 0 ? 1000.0 / stats.mean_interval_ms : 0.0;
  return stats;
}

}  // namespace kinema::msgs
