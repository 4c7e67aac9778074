// What a generation round costs by the number of streams in it, and so how many streams the
// generation node can serve in real time (model/generation/generation_service.h, "Admission").
//
// A round samples the next latent of up to max_batch streams in one MotionGenerator::NextBatch.
// A stream in real time needs one latent per latent period (frames_per_latent / fps), so n
// streams are served in real time when the ceil(n / max_batch) rounds that give each of them a
// latent take at most margin x that period. The cost of a round of n streams is measured for a
// few n at start-up (calibration), interpolated linearly in between and extrapolated past the
// largest measured size, and scaled by how the rounds actually served compare with those
// figures: the moving median of (measured / calibrated) over the last rounds. The scale follows
// a machine that became busier (or a model whose streams got older and slower) within seconds.
#pragma once

#include <deque>
#include <map>
#include <string>

namespace kinema::model {

class RoundCosts {
 public:
  static constexpr int kWindow = 25;  // rounds in the moving median of the scale

  // Sizes of rounds (streams per round) are in [1, max_batch]. Throws std::invalid_argument for
  // max_batch < 1.
  explicit RoundCosts(int max_batch);

  // The calibrated cost of a round of `streams` streams, ms, measured over `rounds` rounds (>= 1),
  // which enter the moving median as ratios of 1. Throws std::invalid_argument for a size outside
  // [1, max_batch] or a cost that is not finite and > 0.
  void SetCalibrated(int streams, double ms, int rounds = 1);
  // Whether any size was calibrated (RoundMs and PeriodMs need one).
  bool calibrated() const { return !calibrated_.empty(); }

  // A round of `streams` streams took `ms`: updates the scale. Ignored before calibration, for a
  // size outside [1, max_batch] and for a time that is not finite and >= 0.
  void Record(int streams, double ms);

  // The estimated cost of a round of n streams (n in [1, max_batch]), ms: the calibrated
  // figures, interpolated, times the scale.
  double RoundMs(int n) const;
  // The estimated time to give each of n streams (n >= 1) one latent: floor(n / max_batch)
  // full rounds and one of the rest, ms.
  double PeriodMs(int n) const;
  double scale() const { return scale_; }
  int max_batch() const { return max_batch_; }

 private:
  double CalibratedMs(int n) const;  // interpolated, unscaled
  void AddRatio(double ratio);       // into the window; updates the scale

  int max_batch_;
  std::map<int, double> calibrated_;  // streams -> ms
  std::deque<double> ratios_;         // measured / calibrated, the last kWindow rounds
  double scale_ = 1.0;                // their median
};

// How many streams the node admits at once.
struct Capacity {
  int streams = 1;        // admitted at most, in [1, max_streams]
  bool real_time = true;  // that many are served in real time; false: not even one stream is
                          // (one is admitted anyway, and underruns show it)
  bool paced = true;      // real-time pacing; false: batch pacing, where only max_streams limits
  double period_ms = 0;   // estimated time to give each of `streams` streams a latent
  double budget_ms = 0;   // the latent period, frames_per_latent / fps
  int max_batch = 1;      // streams per round
};

// The largest n in [1, max_streams] with costs.PeriodMs(n) <= margin * budget_ms (1 when none
// is: real_time false). Uncalibrated costs give max_streams.
Capacity RealTimeCapacity(const RoundCosts& costs, int max_streams, double budget_ms,
                          double margin);

// "3 streams in real time" (or "1 stream, not in real time", or "8 streams, the max_streams of
// batch pacing"), the headline of a capacity.
std::string CapacityHeadline(const Capacity& capacity);
// "(round of 3: 95 ms of 133 ms)" (or "(2 rounds for 10 streams: ...)", or "" in batch pacing):
// the estimate behind a capacity.
std::string CapacityDetail(const Capacity& capacity);

}  // namespace kinema::model
