// The README demo's two prompts, as launch/run.sh sends them: "a person walks forward" starts a
// stream, "a person turns left and waves" is appended, each prompt given 5 s of motion. A trial
// succeeds when the walk advances >= 1 m before the append and, within the appended prompt's
// 5 s, the heading turns left by 45-135 degrees and the right hand waves.
//
// How soon the motion answers the append: the first frame after it whose mean joint speed or
// heading rate leaves the range the preceding second held, by a quarter of that range's width
// plus 0.05 m/s or 5 deg/s (the motion's own noise stays inside it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/evaluation/evaluation.h"

namespace kinema::model {

inline constexpr char kDemoFirstPrompt[] = "a person walks forward";
inline constexpr char kDemoAppendedPrompt[] = "a person turns left and waves";

struct DemoTrial {
  uint64_t seed = 0;
  double walk_advance_m = 0.0;  // before the append
  double turn_deg = 0.0;        // heading change within the appended prompt's motion, + left
  bool waved_right = false;     // the wave_right probe on the appended prompt's motion
  double response_s = -1.0;     // append to the first frame that answers it; < 0: none did
  int appended_latents = 0;
  bool walked() const { return walk_advance_m >= 1.0; }
  bool turned() const { return turn_deg >= 45.0 && turn_deg <= 135.0; }
  bool success() const { return walked() && turned() && waved_right; }
  bool responded_within_1s() const { return response_s >= 0.0 && response_s <= 1.0; }
};

// `seeds` trials, seeds seed, seed + 1, ...; `threads` at once. Throws std::runtime_error when a
// generation fails.
std::vector<DemoTrial> EvaluateDemo(const MotionStreamer& model, int seeds, uint64_t seed,
                                    int threads, const EvaluationProgress& progress = {});

std::string DemoReportJson(const std::vector<DemoTrial>& trials);
std::string DemoReportMarkdown(const std::vector<DemoTrial>& trials);

}  // namespace kinema::model
