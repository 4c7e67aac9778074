// The held-out prompts' evaluation: every prompt of a prompt set (model/evaluation/prompt_set.h)
// generated at several seeds, each motion judged by its probe (model/evaluation/prompt_probes.h),
// and the runs summed per family, per kind of composition, over the prompts that state an amount,
// and overall.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/evaluation/evaluation.h"
#include "model/evaluation/prompt_set.h"

namespace kinema::model {

struct HeldOutOptions {
  std::string prompts;  // a prompt set file
  int seeds = 5;        // generations per prompt
  int max_latents = 0;  // latents per generation before it is cut; 0: the block size - 1
  int threads = 2;      // generations at once, one LibTorch thread each
  uint64_t seed = 1;
};

struct HeldOutTrial {
  uint64_t seed = 0;
  int64_t latents = 0;
  bool ended = false;  // by the end latent
  ProbeResult result;
  double cruising_speed = 0.0;  // walk_forward: MotionMeasures::moving_speed, m/s (else 0)
};

struct HeldOutPromptResult {
  HeldOutPrompt prompt;
  std::vector<HeldOutTrial> trials;
};

// Runs of a group of prompts and how many succeeded.
struct HeldOutGroup {
  std::string name;  // a family, "sequence", "simultaneous", "amounts" or "overall"
  int64_t runs = 0;
  int64_t successes = 0;
  int64_t ended = 0;  // runs that ended by the end latent
  double rate() const { return runs ? static_cast<double>(successes) / runs : 0.0; }
};

// Generates and probes every prompt of options.prompts. Throws PromptSetError for a bad prompt
// set, std::invalid_argument for options out of range, std::runtime_error when a generation
// fails.
std::vector<HeldOutPromptResult> EvaluateHeldOutPrompts(const MotionStreamer& model,
                                                        const HeldOutOptions& options,
                                                        const EvaluationProgress& progress = {});

// Speed words: the median cruising speed of the walk_forward runs whose prompt says slow, says
// no speed, and says fast, m/s (0 where there are none); they should come in that order.
struct SpeedWords {
  double slow = 0.0, plain = 0.0, fast = 0.0;
  int64_t slow_runs = 0, plain_runs = 0, fast_runs = 0;
  bool ordered() const { return slow < plain && plain < fast; }
};
SpeedWords MeasureSpeedWords(const std::vector<HeldOutPromptResult>& results);

// The groups: each single family (in PromptFamilies() order), "sequence", "simultaneous",
// "amounts" (single-family prompts that state a parameter) and "overall" (every run).
std::vector<HeldOutGroup> SummariseHeldOut(const std::vector<HeldOutPromptResult>& results);

}  // namespace kinema::model
