// The quality guard of the fast sampling presets (kinema_quality_guard): for every preset of
// model/sampling/sampling_presets.h, on a trained model, how much motion quality it gives up
// against the exact mode (the published 50-step DDPM in float32), beside its speed.
//
// Measured per preset, on the same held-out prompts (model/evaluation/evaluation.h's probed
// families):
//  * prompt following: the probes' success rate, as kinema_evaluate measures it;
//  * Frechet distance between the preset's generated motions and the exact mode's, on per-clip
//    kinematic features (root speed and height, turning, limb speeds and heights, length),
//    each standardised by the exact set's spread. Two exact sets are generated, with the
//    presets' seeds and with other seeds; a preset is compared with the second, and the floor
//    is the distance between the two (what sampling noise alone gives at this sample size);
//  * per-latent deviation under identical noise: from the same context and the same seed
//    (hence the same x_T), the preset's next latent against the exact mode's, as a fraction of
//    the distance between two exact samples with different seeds (0: identical; 1: as
//    different as an independent sample);
//  * ms per latent and the real-time factor of one stream.
// A preset passes when its quality loss is within QualityBounds; only passing presets are
// offered (SamplingPreset::offered must agree with the committed report: a test checks it).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "model/model_config.h"

namespace kinema::model {

struct QualityBounds {
  double max_success_drop = 0.05;    // prompt-following success rate, absolute (5 points)
  double max_frechet_ratio = 2.0;    // FD(preset, exact) / FD(exact, exact with other seeds)
  double max_deviation_ratio = 1.0;  // no further from exact than an independent exact sample
};

struct QualityGuardOptions {
  std::vector<std::string> presets;  // empty: every preset but "exact"
  int captions_per_family = 6;
  int seeds_per_caption = 2;
  int max_latents = 24;         // latents per generation (~3.2 s of motion)
  int deviation_prompts = 12;   // (prompt, seed) pairs of the deviation measure
  int deviation_positions = 3;  // context lengths per pair: 0 and evenly up to max_latents - 1
  int speed_latents = 40;
  int speed_threads = 1;
  int threads = 2;  // worker threads of the generations (one LibTorch thread each)
  uint64_t seed = 1;
  QualityBounds bounds;
};

struct PresetQuality {
  std::string preset;
  std::string description;
  double success_rate = 0.0;
  double frechet_distance = 0.0;
  double deviation = 0.0;        // mean |preset - exact| of the next latent, same x_T
  double deviation_ratio = 0.0;  // deviation / the exact-vs-exact spread
  double ms_per_latent = 0.0;
  double realtime_factor = 0.0;
  bool passes = false;
  std::string verdict;  // why it passes or not, in words
};

struct QualityGuardReport {
  std::string model;
  int generations = 0;  // per preset
  double exact_success_rate = 0.0;
  double exact_frechet_floor = 0.0;  // FD(exact, exact with other seeds)
  double exact_spread = 0.0;         // mean |exact - exact with another seed| of the next latent
  double exact_ms_per_latent = 0.0;
  double exact_realtime_factor = 0.0;
  QualityBounds bounds;
  std::vector<PresetQuality> presets;
  double seconds = 0.0;
};

using QualityGuardProgress = std::function<void(const std::string& line)>;

// Loads `bundle` once per preset (the precision is a load-time property) and measures it.
// Throws what loading throws, std::invalid_argument for an unknown preset or bad options.
QualityGuardReport RunQualityGuard(const ModelBundle& bundle, const std::string& model_path,
                                   const QualityGuardOptions& options,
                                   const QualityGuardProgress& progress = {});

std::string QualityGuardJson(const QualityGuardReport& report);
std::string QualityGuardMarkdown(const QualityGuardReport& report);

// The Frechet distance between Gaussians fitted to two sets of feature rows (each row one
// sample): |mu_a - mu_b|^2 + tr(S_a + S_b - 2 (S_a S_b)^(1/2)). Needs >= 2 rows each and equal
// widths (std::invalid_argument otherwise).
double FrechetDistance(const std::vector<std::vector<double>>& a,
                       const std::vector<std::vector<double>>& b);

}  // namespace kinema::model
