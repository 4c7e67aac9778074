#include "model/generation/round_costs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <stdexcept>
#include <vector>

namespace kinema::model {

RoundCosts::RoundCosts(int max_batch) : max_batch_(max_batch) {
  if (max_batch < 1) throw std::invalid_argument("RoundCosts: max_batch must be >= 1");
}

void RoundCosts::SetCalibrated(int streams, double ms, int rounds) {
  if (streams < 1 || streams > max_batch_) {
    throw std::invalid_argument("RoundCosts: a round of " + std::to_string(streams) +
                                " streams; max_batch is " + std::to_string(max_batch_));
  }
  if (!std::isfinite(ms) || ms <= 0) {
    throw std::invalid_argument("RoundCosts: the cost of a round must be finite and > 0, got " +
                                std::to_string(ms));
  }
  calibrated_[streams] = ms;
  // The calibrated rounds are samples too: one slow round alone moves nothing.
  for (int r = 0; r < std::max(rounds, 1); ++r) AddRatio(1.0);
}

void RoundCosts::Record(int streams, double ms) {
  if (calibrated_.empty() || streams < 1 || streams > max_batch_ || !std::isfinite(ms) || ms < 0) {
    return;
  }
  AddRatio(ms / CalibratedMs(streams));
}

void RoundCosts::AddRatio(double ratio) {
  ratios_.push_back(ratio);
  if (static_cast<int>(ratios_.size()) > kWindow) ratios_.pop_front();
  std::vector<double> sorted(ratios_.begin(), ratios_.end());
  const size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + mid, sorted.end());
  scale_ = sorted[mid];
  if (sorted.size() % 2 == 0) {  // the mean of the two middle ones
    scale_ = (scale_ + *std::max_element(sorted.begin(), sorted.begin() + mid)) / 2;
  }
}

double RoundCosts::CalibratedMs(int n) const {
  if (calibrated_.empty()) throw std::logic_error("RoundCosts: not calibrated");
  const auto above = calibrated_.lower_bound(n);
  if (above != calibrated_.end() && above->first == n) return above->second;
  if (above == calibrated_.begin()) {  // below the smallest size: proportionally less
    return above->second * n / above->first;
  }
  const auto below = std::prev(above);
  if (above != calibrated_.end()) {  // between two sizes
    const double t = static_cast<double>(n - below->first) / (above->first - below->first);
    return below->second + t * (above->second - below->second);
  }
  // Past the largest size: along the last segment (proportionally with a single size), never
  // cheaper than the largest size's round.
  if (below == calibrated_.begin()) return below->second * n / below->first;
  const auto before = std::prev(below);
  const double slope = (below->second - before->second) / (below->first - before->first);
  return below->second + std::max(0.0, slope) * (n - below->first);
}

double RoundCosts::RoundMs(int n) const { return CalibratedMs(n) * scale_; }

double RoundCosts::PeriodMs(int n) const {
  const int full = n / max_batch_;
  const int rest = n % max_batch_;
  return (full > 0 ? full * RoundMs(max_batch_) : 0.0) + (rest > 0 ? RoundMs(rest) : 0.0);
}

Capacity RealTimeCapacity(const RoundCosts& costs, int max_streams, double budget_ms,
                          double margin) {
  Capacity c;
  c.budget_ms = budget_ms;
  c.max_batch = costs.max_batch();
  if (!costs.calibrated()) {
    c.streams = max_streams;
    return c;
  }
  c.streams = 0;
  for (int n = 1; n <= max_streams && costs.PeriodMs(n) <= margin * budget_ms; ++n) c.streams = n;
  c.real_time = c.streams > 0;
  c.streams = std::max(c.streams, 1);
  c.period_ms = costs.PeriodMs(c.streams);
  return c;
}

std::string CapacityHeadline(const Capacity& c) {
  const std::string streams = std::to_string(c.streams) + (c.streams == 1 ? " stream" : " streams");
  if (!c.paced) return streams + ", the max_streams of batch pacing";
  return streams + (c.real_time ? " in real time" : ", not in real time");
}

std::string CapacityDetail(const Capacity& c) {
  if (!c.paced) return "";
  char times[64];
  std::snprintf(times, sizeof(times), "%.0f ms of %.0f ms", c.period_ms, c.budget_ms);
  if (c.streams <= c.max_batch)
    return "(round of " + std::to_string(c.streams) + ": " + times + ")";
  const int rounds = (c.streams + c.max_batch - 1) / c.max_batch;
  return "(" + std::to_string(rounds) + " rounds for " + std::to_string(c.streams) +
         " streams: " + times + ")";
}

}  // namespace kinema::model
