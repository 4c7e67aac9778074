// Named speed/quality trade-offs of sampling: a sampler, its steps and the weight precision of
// the linear layers. "exact" is the published implementation (the parity suite's mode); the
// others are measured against it by kinema_quality_guard and bench/fast_sampling_bench
// (docs/fast_sampling/README.md; the figures are in docs/results.md).
//
// The sampler and steps can be chosen per stream (StreamOptions, MotionCommand); the precision
// is a property of the loaded model (PrecisionConfig), so a preset applies to a whole model.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/model_config.h"
#include "model/sampling/sampling_method.h"

namespace kinema::model {

struct SamplingPreset {
  std::string name;
  SamplingMethod sampler = SamplingMethod::kDdpm;
  int steps = 50;  // of the model's diffusion.train_steps (50 for the published model)
  PrecisionConfig precision;
  std::string description;
  // Passed the quality guard on the default model (docs/fast_sampling/quality_guard.md; a
  // test keeps this and the committed report in agreement). Only offered presets are
  // selectable by name in the nodes ("exact" always is).
  bool offered = false;
};

// Every preset, "exact" first.
const std::vector<SamplingPreset>& SamplingPresets();
// The preset `name`; throws std::invalid_argument naming it and listing the known ones.
const SamplingPreset& FindSamplingPreset(const std::string& name);
// The preset `name` if it is offered; throws std::invalid_argument saying whether it is unknown
// or did not pass the quality guard, and listing the offered ones.
const SamplingPreset& FindOfferedPreset(const std::string& name);
// The offered presets' names, comma-separated ("exact, ddpm25-bf16").
std::string OfferedPresetNames();
// `config` with the preset applied: its precision, and its sampler and steps as the streams'
// default (steps clamped to diffusion.train_steps).
ModelConfig WithPreset(ModelConfig config, const SamplingPreset& preset);

// Bytes of linear-layer weights one latent of one guided stream reads, by part, at the
// config's precision (model/kernels/packed_linear.h's layout, padding included).
struct LatentWeightBytes {
  uint64_t transformer = 0;      // one KV-cached step (both guidance rows share the read)
  uint64_t head_modulation = 0;  // once per latent (every step's rows at once)
  uint64_t head_step = 0;        // once per denoising step
  // A latent of `streams` streams sampled together with `steps` steps: each stream's own
  // transformer step, then the batched head.
  uint64_t Total(int steps, int streams) const {
    return transformer * streams + head_modulation + head_step * steps;
  }
};
LatentWeightBytes LinearWeightBytes(const ModelConfig& config);

}  // namespace kinema::model
