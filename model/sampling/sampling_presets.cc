#include "model/sampling/sampling_presets.h"

#include <algorithm>
#include <stdexcept>

#include "model/kernels/packed_linear.h"
#include "msgs/strings.h"

namespace kinema::model {
namespace {

using kernels::WeightPrecision;

PrecisionConfig Precision(WeightPrecision transformer, WeightPrecision head,
                          WeightPrecision head_modulation) {
  PrecisionConfig p;
  p.transformer = transformer;
  p.head = head;
  p.head_modulation = head_modulation;
  return p;
}

// Bytes PackedLinear reads for a [out, in] weight: whole panels, plus int8's column scales.
uint64_t PackedBytes(int64_t out, int64_t in, WeightPrecision precision) {
  const int64_t columns =
      (out + kernels::kPanelColumns - 1) / kernels::kPanelColumns * kernels::kPanelColumns;
  switch (precision) {
    case WeightPrecision::kFloat32:
      return static_cast<uint64_t>(columns * in * 4);
    case WeightPrecision::kBFloat16:
    case WeightPrecision::kFloat16:
      return static_cast<uint64_t>(columns * in * 2);
    case WeightPrecision::kInt8:
      return static_cast<uint64_t>(columns * (in + 4));
  }
  return 0;
}

}  // namespace

const std::vector<SamplingPreset>& SamplingPresets() {
  static const std::vector<SamplingPreset> presets = [] {
    constexpr WeightPrecision f32 = WeightPrecision::kFloat32;
    constexpr WeightPrecision bf16 = WeightPrecision::kBFloat16;
    constexpr WeightPrecision i8 = WeightPrecision::kInt8;
    const PrecisionConfig float32 = Precision(f32, f32, f32);
    const PrecisionConfig bfloat16 = Precision(bf16, bf16, bf16);
    const PrecisionConfig int8 = Precision(i8, i8, bf16);  // the modulation layer stays bf16
    const auto preset = [](std::string name, SamplingMethod sampler, int steps,
                           PrecisionConfig precision, std::string description, bool offered) {
      SamplingPreset p;
      p.name = std::move(name);
      p.sampler = sampler;
      p.steps = steps;
      p.precision = precision;
      p.description = std::move(description);
      p.offered = offered;
      return p;
    };
    using M = SamplingMethod;
    // `offered`: the verdicts of docs/fast_sampling/quality_guard.json.
    return std::vector<SamplingPreset>{
        preset("exact", M::kDdpm, 50, float32, "the published sampler: 50-step DDPM, float32",
               true),
        preset("ddpm25-bf16", M::kDdpm, 25, bfloat16, "DDPM respaced to 25 steps, bfloat16", true),
        preset("ddpm25-int8", M::kDdpm, 25, int8,
               "DDPM respaced to 25 steps, int8 + bf16 modulation", false),
        preset("ddpm15-bf16", M::kDdpm, 15, bfloat16, "DDPM respaced to 15 steps, bfloat16", false),
        preset("ddpm15-int8", M::kDdpm, 15, int8,
               "DDPM respaced to 15 steps, int8 + bf16 modulation", false),
        preset("ddpm10-bf16", M::kDdpm, 10, bfloat16, "DDPM respaced to 10 steps, bfloat16", false),
        preset("ddpm10-int8", M::kDdpm, 10, int8,
               "DDPM respaced to 10 steps, int8 + bf16 modulation", false),
        preset("dpm10", M::kDpmSolver, 10, float32, "DPM-Solver++(2M), 10 steps, float32", false),
        preset("dpm10-bf16", M::kDpmSolver, 10, bfloat16, "DPM-Solver++(2M), 10 steps, bfloat16",
               false),
        preset("dpm10-int8", M::kDpmSolver, 10, int8,
               "DPM-Solver++(2M), 10 steps, int8 + bf16 modulation", false),
        preset("dpm6-int8", M::kDpmSolver, 6, int8,
               "DPM-Solver++(2M), 6 steps, int8 + bf16 modulation", false),
        preset("ddim10-bf16", M::kDdim, 10, bfloat16, "DDIM, 10 steps, bfloat16", false),
    };
  }();
  return presets;
}

const SamplingPreset& FindSamplingPreset(const std::string& name) {
  std::string known;
  for (const SamplingPreset& p : SamplingPresets()) {
    if (p.name == name) return p;
    known += (known.empty() ? "" : ", ") + p.name;
  }
  throw std::invalid_argument("unknown sampling preset '" + name + "' (known: " + known + ")");
}

std::string OfferedPresetNames() {
  std::vector<std::string> names;
  for (const SamplingPreset& p : SamplingPresets()) {
    if (p.offered) names.push_back(p.name);
  }
  return msgs::Join(names);
}

const SamplingPreset& FindOfferedPreset(const std::string& name) {
  const std::vector<SamplingPreset>& presets = SamplingPresets();
  const auto p = std::find_if(presets.begin(), presets.end(), [&](const SamplingPreset& candidate) {
    return candidate.name == name;
  });
  if (p == presets.end() || !p->offered) {
    throw std::invalid_argument("sampling preset '" + name + "' is " +
                                (p == presets.end()
                                     ? "unknown"
                                     : "not offered: it did not pass the quality guard "
                                       "(docs/fast_sampling/quality_guard.md)") +
                                "; offered: " + OfferedPresetNames());
  }
  return *p;
}

ModelConfig WithPreset(ModelConfig config, const SamplingPreset& preset) {
  config.precision = preset.precision;
  config.diffusion.sampler = preset.sampler;
  config.diffusion.sampling_steps = std::min(preset.steps, config.diffusion.train_steps);
  return config;
}

LatentWeightBytes LinearWeightBytes(const ModelConfig& c) {
  LatentWeightBytes bytes;
  const int64_t d = c.transformer.embed_dim;
  const int64_t hidden = c.transformer.ResolvedMlpHidden();
  const WeightPrecision t = c.precision.transformer;
  // A KV-cached step is one latent token (wte) through every layer and out_proj.
  bytes.transformer = PackedBytes(d, c.tae.latent_dim, t) + PackedBytes(d, d, t);
  const uint64_t layer = PackedBytes(3 * d, d, t) + PackedBytes(d, d, t) +
                         2 * PackedBytes(hidden, d, t) + PackedBytes(d, hidden, t);
  bytes.transformer += layer * static_cast<uint64_t>(c.transformer.layers);
  const int64_t w = c.head.width;
  const int64_t modulation = (3 * static_cast<int64_t>(c.head.blocks) + 2) * w;
  bytes.head_modulation = PackedBytes(w, d, c.precision.head_modulation) +
                          PackedBytes(modulation, w, c.precision.head_modulation);
  const WeightPrecision h = c.precision.head;
  bytes.head_step = PackedBytes(w, c.tae.latent_dim, h) + PackedBytes(c.tae.latent_dim, w, h) +
                    2 * PackedBytes(w, w, h) * static_cast<uint64_t>(c.head.blocks);
  return bytes;
}

}  // namespace kinema::model
