#include "model/sampling/latent_sampler.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace kinema::model {
namespace {

// Sample() runs the batch loop on one item through this view of its denoiser.
class SingleItemDenoiser final : public BatchDenoiser {
 public:
  explicit SingleItemDenoiser(Denoiser& denoiser) : denoiser_(denoiser) {}
  int latent_dim() const override { return denoiser_.latent_dim(); }
  void SetConditions(int /*count*/, const float* const* cond, const float* const* uncond) override {
    guided_ = uncond[0] != nullptr;
    denoiser_.SetConditions(cond[0], uncond[0]);
  }
  void PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) override {
    denoiser_.PredictNoise(step, x, eps_cond, guided_ ? eps_uncond : nullptr);
  }

 private:
  Denoiser& denoiser_;
  bool guided_ = false;
};

// log(alpha / sigma) of a cumulative alpha; +inf at abar = 1 (the clean end of the chain).
double HalfLogSnr(double alpha_bar) {
  return 0.5 * std::log(alpha_bar) - 0.5 * std::log1p(-alpha_bar);
}

}  // namespace

DiffusionSampler::DiffusionSampler(DdpmSchedule schedule, SamplingMethod method)
    : schedule_(std::move(schedule)), method_(method) {
  if (method_ == SamplingMethod::kDdpm) return;
  for (int step = 0; step < schedule_.steps(); ++step) ode_steps_.push_back(MakeOdeStep(step));
}

// From respaced step `step` (alpha_bar a, sigma s) to the previous one (alpha_bar a', s'):
// x' = (s'/s) x + (alpha' - s' alpha / s) D. With D = x0 this is DDIM (eta = 0) and DPM-Solver++'s
// first-order step alike; DPM-Solver++(2M) extrapolates D from this x0 and the previous step's
// with r = h_previous / h over the half-log-SNR lambda.
DiffusionSampler::OdeStep DiffusionSampler::MakeOdeStep(int step) const {
  const double ab = schedule_.alphas_cumprod[step];
  const double ab_to = schedule_.alphas_cumprod_prev[step];
  const double alpha = std::sqrt(ab), sigma = std::sqrt(1.0 - ab);
  const double alpha_to = std::sqrt(ab_to), sigma_to = std::sqrt(1.0 - ab_to);
  OdeStep c;
  c.sqrt_recip_alphas_cumprod = static_cast<float>(schedule_.sqrt_recip_alphas_cumprod[step]);
  c.sqrt_recipm1_alphas_cumprod = static_cast<float>(schedule_.sqrt_recipm1_alphas_cumprod[step]);
  c.x_coefficient = static_cast<float>(sigma_to / sigma);
  c.x0_coefficient = static_cast<float>(alpha_to - sigma_to * alpha / sigma);
  const bool first = step == schedule_.steps() - 1;
  const bool last = ab_to >= 1.0;  // lambda' is infinite: only the first-order step is defined
  if (method_ == SamplingMethod::kDpmSolver && !first && !last) {
    const double lambda = HalfLogSnr(ab);
    const double h = HalfLogSnr(ab_to) - lambda;
    const double h_previous = lambda - HalfLogSnr(schedule_.alphas_cumprod[step + 1]);
    c.previous_weight = static_cast<float>(h / (2.0 * h_previous));
  }
  return c;
}

void DiffusionSampler::Sample(Denoiser& denoiser, const float* cond, const float* uncond,
                              const SampleSettings& settings, NoiseSource& noise, float* latent,
                              SamplerTrace* trace) const {
  SingleItemDenoiser single(denoiser);
  BatchItem item;
  item.cond = cond;
  item.uncond = uncond;
  item.settings = settings;
  item.noise = &noise;
  item.latent = latent;
  item.trace = trace;
  SampleBatch(single, {item});
}

void DiffusionSampler::SampleBatch(BatchDenoiser& denoiser,
                                   const std::vector<BatchItem>& items) const {
  const int n = denoiser.latent_dim();
  const int steps = schedule_.steps();
  const int count = static_cast<int>(items.size());
  if (count == 0) return;
  std::vector<const float*> conds(count), unconds(count);
  std::vector<char> guided(count);
  for (int b = 0; b < count; ++b) {
    const BatchItem& item = items[b];
    if (!item.noise || !item.latent || !item.cond) {
      throw std::invalid_argument("SampleBatch: item " + std::to_string(b) +
                                  " lacks a condition, a noise source or an output latent");
    }
    guided[b] = item.uncond != nullptr && item.settings.cfg_scale != 1.0f;
    conds[b] = item.cond;
    unconds[b] = guided[b] ? item.uncond : nullptr;
    if (item.trace) {
      item.trace->x.resize(static_cast<size_t>(steps) * n);
      item.trace->eps.resize(static_cast<size_t>(steps) * n);
      item.trace->sample.resize(static_cast<size_t>(steps) * n);
    }
  }
  denoiser.SetConditions(count, conds.data(), unconds.data());
  const size_t rows = static_cast<size_t>(count) * n;
  std::vector<float> buffer(5 * rows + n);  // once per batch of latents, not per step
  float* x = buffer.data();
  float* eps_c = x + rows;
  float* eps_u = eps_c + rows;
  float* eps = eps_u + rows;
  float* x0_previous = eps + rows;  // DPM-Solver++: the previous step's x0 of each item
  float* draw = x0_previous + rows;

  for (int b = 0; b < count; ++b) items[b].noise->Normal(x + static_cast<size_t>(b) * n, n);
  for (int s = 0; s < steps; ++s) {
    const int step = steps - 1 - s;
    denoiser.PredictNoise(step, x, eps_c, eps_u);
    const DdpmStepCoefficients ddpm = method_ == SamplingMethod::kDdpm
                                          ? StepCoefficients(schedule_, step)
                                          : DdpmStepCoefficients{};
    for (int b = 0; b < count; ++b) {  // each item on its own, as Sample() computes it
      const BatchItem& item = items[b];
      const size_t row = static_cast<size_t>(b) * n;
      float* xb = x + row;
      float* eb = eps + row;
      if (guided[b]) {
        for (int i = 0; i < n; ++i) {
          const float difference = eps_c[row + i] - eps_u[row + i];
          eb[i] = eps_u[row + i] + item.settings.cfg_scale * difference;
        }
      } else {
        std::copy(eps_c + row, eps_c + row + n, eb);
      }
      if (item.trace) {
        std::copy(xb, xb + n, item.trace->x.begin() + static_cast<size_t>(s) * n);
        std::copy(eb, eb + n, item.trace->eps.begin() + static_cast<size_t>(s) * n);
      }
      if (method_ == SamplingMethod::kDdpm) {
        DdpmMean(ddpm, xb, eb, n, xb, nullptr);  // x <- mean (each element reads its own x first)
        item.noise->Normal(draw, n);
        DdpmAddNoise(ddpm, xb, draw, item.settings.temperature, n, xb);
      } else {
        const OdeStep& c = ode_steps_[step];
        float* previous = x0_previous + row;
        for (int i = 0; i < n; ++i) {
          float x0 = c.sqrt_recip_alphas_cumprod * xb[i] - c.sqrt_recipm1_alphas_cumprod * eb[i];
          if (schedule_.clip_x0 > 0) x0 = std::clamp(x0, -schedule_.clip_x0, schedule_.clip_x0);
          const float d = c.previous_weight == 0.0f
                              ? x0
                              : (1.0f + c.previous_weight) * x0 - c.previous_weight * previous[i];
          previous[i] = x0;
          xb[i] = c.x_coefficient * xb[i] + c.x0_coefficient * d;
        }
      }
      if (item.trace)
        std::copy(xb, xb + n, item.trace->sample.begin() + static_cast<size_t>(s) * n);
    }
  }
  for (int b = 0; b < count; ++b) {
    std::copy(x + static_cast<size_t>(b) * n, x + static_cast<size_t>(b + 1) * n, items[b].latent);
  }
}

}  // namespace kinema::model
