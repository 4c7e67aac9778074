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

// The batch's conditions as the denoiser takes them: an item's uncond only where it is guided
// (it has one and cfg_scale != 1).
struct BatchConditions {
  std::vector<const float*> cond, uncond;
  std::vector<char> guided;
};

// Checks the items, sizes their traces for `steps` steps of `n` values and gathers their
// conditions. Throws std::invalid_argument for an item without a condition, a noise source or
// an output latent.
BatchConditions PrepareItems(const std::vector<BatchItem>& items, int steps, int n) {
  const int count = static_cast<int>(items.size());
  BatchConditions c{std::vector<const float*>(count), std::vector<const float*>(count),
                    std::vector<char>(count)};
  for (int b = 0; b < count; ++b) {
    const BatchItem& item = items[b];
    if (!item.noise || !item.latent || !item.cond) {
      throw std::invalid_argument("SampleBatch: item " + std::to_string(b) +
                                  " lacks a condition, a noise source or an output latent");
    }
    c.guided[b] = item.uncond != nullptr && item.settings.cfg_scale != 1.0f;
    c.cond[b] = item.cond;
    c.uncond[b] = c.guided[b] ? item.uncond : nullptr;
    if (item.trace) {
      item.trace->x.resize(static_cast<size_t>(steps) * n);
      item.trace->eps.resize(static_cast<size_t>(steps) * n);
      item.trace->sample.resize(static_cast<size_t>(steps) * n);
    }
  }
  return c;
}

// The noise prediction eps [n] of one item: classifier-free guidance of the conditional and
// unconditional predictions at `cfg_scale`, or the conditional one alone.
void GuidedNoise(bool guided, float cfg_scale, const float* eps_cond, const float* eps_uncond,
                 int n, float* eps) {
  if (guided) {
    for (int i = 0; i < n; ++i) {
      const float difference = eps_cond[i] - eps_uncond[i];
      eps[i] = eps_uncond[i] + cfg_scale * difference;
    }
  } else {
    std::copy(eps_cond, eps_cond + n, eps);
  }
}

// Stores `values` [n] as step `s` of a trace's `series` [steps * n].
void Record(const float* values, int s, int n, std::vector<float>* series) {
  std::copy(values, values + n, series->begin() + static_cast<size_t>(s) * n);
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

void DiffusionSampler::Update(int step, const DdpmStepCoefficients& ddpm, const BatchItem& item,
                              const float* eps, int n, float* x0_previous, float* draw,
                              float* x) const {
  if (method_ == SamplingMethod::kDdpm) {
    DdpmMean(ddpm, x, eps, n, x, nullptr);  // x <- mean (each element reads its own x first)
    item.noise->Normal(draw, n);
    DdpmAddNoise(ddpm, x, draw, item.settings.temperature, n, x);
    return;
  }
  const OdeStep& c = ode_steps_[step];
  for (int i = 0; i < n; ++i) {
    float x0 = c.sqrt_recip_alphas_cumprod * x[i] - c.sqrt_recipm1_alphas_cumprod * eps[i];
    if (schedule_.clip_x0 > 0) x0 = std::clamp(x0, -schedule_.clip_x0, schedule_.clip_x0);
    const float d = c.previous_weight == 0.0f
                        ? x0
                        : (1.0f + c.previous_weight) * x0 - c.previous_weight * x0_previous[i];
    x0_previous[i] = x0;
    x[i] = c.x_coefficient * x[i] + c.x0_coefficient * d;
  }
}

void DiffusionSampler::SampleBatch(BatchDenoiser& denoiser,
                                   const std::vector<BatchItem>& items) const {
  const int n = denoiser.latent_dim();
  const int steps = schedule_.steps();
  const int count = static_cast<int>(items.size());
  if (count == 0) return;
  const BatchConditions conditions = PrepareItems(items, steps, n);
  denoiser.SetConditions(count, conditions.cond.data(), conditions.uncond.data());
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
      GuidedNoise(conditions.guided[b], item.settings.cfg_scale, eps_c + row, eps_u + row, n,
                  eps + row);
      if (item.trace) {
        Record(x + row, s, n, &item.trace->x);
        Record(eps + row, s, n, &item.trace->eps);
      }
      Update(step, ddpm, item, eps + row, n, x0_previous + row, draw, x + row);
      if (item.trace) Record(x + row, s, n, &item.trace->sample);
    }
  }
  for (int b = 0; b < count; ++b) {
    std::copy(x + static_cast<size_t>(b) * n, x + static_cast<size_t>(b + 1) * n, items[b].latent);
  }
}

}  // namespace kinema::model
