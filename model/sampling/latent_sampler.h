// Sampling one latent from the diffusion head: the sampler interface, the published sampler
// (DDPM, cosine schedule, classifier-free guidance, temperature) and two few-step samplers on
// the same model (DDIM, DPM-Solver++).
//
// The sampler owns the denoising loop and its arithmetic on latent_dim numbers; the network
// that predicts the noise is a Denoiser (the diffusion head, model/torch/). The stop at the end
// latent is the stream's decision (model/motion_generator.h), made on the sampled latent.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/motion_generator.h"
#include "model/sampling/ddpm.h"
#include "model/sampling/noise.h"
#include "model/sampling/sampling_method.h"

namespace kinema::model {

// Predicts the noise in x_t for the conditional and the unconditional branch.
class Denoiser {
 public:
  virtual ~Denoiser() = default;
  virtual int latent_dim() const = 0;
  // Called once per latent, before its steps, with the transformer outputs [cond_dim] of both
  // branches (`uncond` null: conditional branch only). Implementations may precompute
  // everything that does not depend on x here.
  virtual void SetConditions(const float* cond, const float* uncond) = 0;
  // eps_cond [latent_dim] (and eps_uncond unless it is null) for x [latent_dim] at respaced
  // step `step` of the sampler's schedule. Both branches see the same x.
  virtual void PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) = 0;
};

// Predicts the noise for several latents at once (one per stream of a batch): the batched
// Denoiser. Item i is guided (conditional and unconditional branch) or not, per item.
class BatchDenoiser {
 public:
  virtual ~BatchDenoiser() = default;
  virtual int latent_dim() const = 0;
  // Called once per batch of latents, before their steps, with `count` items: cond[i] and
  // uncond[i] are transformer outputs [cond_dim]; uncond[i] null: item i runs the conditional
  // branch only. The pointers need not stay valid after the call.
  virtual void SetConditions(int count, const float* const* cond, const float* const* uncond) = 0;
  // For x [count, latent_dim] (item-major) at respaced step `step`: eps_cond [count,
  // latent_dim], and the rows of eps_uncond [count, latent_dim] of the guided items (the others
  // are left as they are). Both branches of an item see its x. `count` is SetConditions'.
  virtual void PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) = 0;
};

struct SampleSettings {
  float cfg_scale = 4.0f;    // eps = eps_uncond + cfg_scale (eps_cond - eps_uncond); 1: cond only
  float temperature = 1.0f;  // multiplies DDPM's per-step noise (DDIM and DPM-Solver++ have none)
};

class LatentSampler {
 public:
  virtual ~LatentSampler() = default;
  // The model timesteps the steps use, in step order (index = respaced step).
  virtual const std::vector<int64_t>& timesteps() const = 0;
  // Samples one latent [latent_dim] into `latent`, drawing from `noise`. `trace`, if given,
  // receives every step's x, eps and x_{t-1}.
  virtual void Sample(Denoiser& denoiser, const float* cond, const float* uncond,
                      const SampleSettings& settings, NoiseSource& noise, float* latent,
                      SamplerTrace* trace) const = 0;
};

// One latent of a batch (DiffusionSampler::SampleBatch): what Sample() takes for one stream.
struct BatchItem {
  const float* cond = nullptr;    // [cond_dim], the conditional transformer output
  const float* uncond = nullptr;  // [cond_dim], the unconditional one; null: conditional only
  SampleSettings settings;
  NoiseSource* noise = nullptr;   // this item's own source
  float* latent = nullptr;        // [latent_dim], receives the sample
  SamplerTrace* trace = nullptr;  // optional, as in Sample()
};

// The sampler of a schedule and a method: x_T ~ N(0, I) (latent_dim draws), then for the
// schedule's steps T-1..0 a guided noise prediction and the method's update. DDPM draws
// latent_dim noise values at every step (step 0 included, where the noise is masked) as the
// reference does; DDIM and DPM-Solver++ draw only x_T. With a schedule that sets clip_x0, every
// method clamps its x0 predictions.
class DiffusionSampler final : public LatentSampler {
 public:
  explicit DiffusionSampler(DdpmSchedule schedule, SamplingMethod method = SamplingMethod::kDdpm);
  const std::vector<int64_t>& timesteps() const override { return schedule_.timestep_map; }
  const DdpmSchedule& schedule() const { return schedule_; }
  SamplingMethod method() const { return method_; }
  void Sample(Denoiser& denoiser, const float* cond, const float* uncond,
              const SampleSettings& settings, NoiseSource& noise, float* latent,
              SamplerTrace* trace) const override;
  // Samples one latent for each item with one denoiser call per step for the whole batch.
  // Each item gets exactly what Sample() with its cond, uncond, settings and noise would give
  // (the same draws from its own source, in the same order; the same arithmetic), up to the
  // float rounding of the batched network. An item is guided, as in Sample(), when it has an
  // uncond and cfg_scale != 1. A non-finite value stays in its item. Throws
  // std::invalid_argument for an item without a condition, a noise source or a latent.
  void SampleBatch(BatchDenoiser& denoiser, const std::vector<BatchItem>& items) const;

 private:
  // The float32 coefficients of one deterministic (DDIM / DPM-Solver++) step.
  struct OdeStep {
    float sqrt_recip_alphas_cumprod = 0;    // x0 = a x - b eps
    float sqrt_recipm1_alphas_cumprod = 0;  // b
    float x_coefficient = 0;                // x' = x_coefficient x + x0_coefficient D
    float x0_coefficient = 0;
    float previous_weight = 0;  // DPM-Solver++: D = (1 + w) x0 - w x0_previous; 0: first order
  };
  OdeStep MakeOdeStep(int step) const;
  // One item's update at respaced step `step`, x [n] in place from its guided noise eps [n]:
  // DDPM's (coefficients `ddpm`, drawing `n` values into `draw` from the item's noise) or the
  // deterministic one (reading and replacing the item's previous x0 [n]).
  void Update(int step, const DdpmStepCoefficients& ddpm, const BatchItem& item, const float* eps,
              int n, float* x0_previous, float* draw, float* x) const;

  DdpmSchedule schedule_;
  SamplingMethod method_;
  std::vector<OdeStep> ode_steps_;  // [steps], by respaced step; empty for DDPM
};

}  // namespace kinema::model
