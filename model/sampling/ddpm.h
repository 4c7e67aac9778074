// The DDPM noise schedule and one reverse step, computed exactly as the published sampler does
// (guided-diffusion's GaussianDiffusion + SpacedDiffusion, epsilon prediction, FIXED_SMALL
// variance, no clipping of x0 unless a model config sets diffusion.clip_x0).
//
// The schedule is float64 (as the reference holds it); a step gathers its coefficients and
// rounds them to float32, then computes in float32 in the reference's order of operations.
// Plain C++, no LibTorch: the sampler (model/sampling/latent_sampler.h) calls it on 16 numbers a
// step.
#pragma once

#include <cstdint>
#include <vector>

namespace kinema::model {

// Index i is the respaced step; sampling runs i = steps() - 1 down to 0.
struct DdpmSchedule {
  std::vector<double> base_betas;     // [train_steps] the named schedule before respacing
  std::vector<int64_t> timestep_map;  // [steps] model timestep of step i (identity if not respaced)
  std::vector<double> betas;          // [steps]
  std::vector<double> alphas_cumprod;                  // [steps]
  std::vector<double> alphas_cumprod_prev;             // [steps]
  std::vector<double> sqrt_alphas_cumprod;             // [steps]
  std::vector<double> sqrt_one_minus_alphas_cumprod;   // [steps]
  std::vector<double> sqrt_recip_alphas_cumprod;       // [steps]
  std::vector<double> sqrt_recipm1_alphas_cumprod;     // [steps]
  std::vector<double> posterior_variance;              // [steps], entry 0 is 0
  std::vector<double> posterior_log_variance_clipped;  // [steps], entry 0 replaced by entry 1
  std::vector<double> posterior_mean_coef1;            // [steps] multiplies x0
  std::vector<double> posterior_mean_coef2;            // [steps] multiplies x_t
  float clip_x0 = 0;  // bound on |x0| before the posterior mean; 0: none (the published sampler)

  int steps() const { return static_cast<int>(betas.size()); }
};

// The cosine schedule of Nichol & Dhariwal over `train_steps` steps,
// alpha_bar(s) = cos^2((s + 0.008) / 1.008 * pi / 2), betas clipped at 0.999, respaced to
// `sampling_steps` evenly spaced steps (the published model: 50 of 50, i.e. no respacing).
// Throws std::invalid_argument unless 1 <= sampling_steps <= train_steps.
// `clip_x0` > 0 clamps every predicted x0 to [-clip_x0, clip_x0] (DiffusionConfig::clip_x0).
DdpmSchedule MakeCosineSchedule(int train_steps, int sampling_steps, float clip_x0 = 0);

// The float32 coefficients of one step, gathered from the float64 schedule.
struct DdpmStepCoefficients {
  float sqrt_recip_alphas_cumprod = 0;
  float sqrt_recipm1_alphas_cumprod = 0;
  float posterior_mean_coef1 = 0;
  float posterior_mean_coef2 = 0;
  float variance = 0;      // posterior_variance
  float log_variance = 0;  // posterior_log_variance_clipped
  bool add_noise = true;   // false at step 0
  float clip_x0 = 0;       // the schedule's; 0: x0 is not clipped
};
DdpmStepCoefficients StepCoefficients(const DdpmSchedule& schedule, int step);

// p_mean_variance for `n` values: x0 = sqrt(1/abar) x - sqrt(1/abar - 1) eps (clamped to
// +-clip_x0 if that is set), mean = coef1 x0 + coef2 x. Arrays are [n]; outputs may be null when
// not wanted.
void DdpmMean(const DdpmStepCoefficients& c, const float* x, const float* eps, int n, float* mean,
              float* pred_xstart);

// p_sample: mean + [step > 0] exp(log_variance / 2) noise temperature, from `mean` [n] and the
// standard normal `noise` [n]. (Temperature scales only this per-step noise.) `out` may alias
// `mean`.
void DdpmAddNoise(const DdpmStepCoefficients& c, const float* mean, const float* noise,
                  float temperature, int n, float* out);

}  // namespace kinema::model
