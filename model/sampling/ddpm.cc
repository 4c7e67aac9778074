#include "model/sampling/ddpm.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

namespace kinema::model {
namespace {

// guided-diffusion's space_timesteps(num_timesteps, [count]) for a single section.
std::vector<int64_t> SpaceTimesteps(int num_timesteps, int count) {
  const double stride = count <= 1 ? 1.0 : static_cast<double>(num_timesteps - 1) / (count - 1);
  std::set<int64_t> steps;
  double index = 0.0;
  for (int i = 0; i < count; ++i) {
    steps.insert(static_cast<int64_t>(std::nearbyint(index)));  // Python round(): half to even
    index += stride;
  }
  return {steps.begin(), steps.end()};
}

}  // namespace

DdpmSchedule MakeCosineSchedule(int train_steps, int sampling_steps, float clip_x0) {
  if (train_steps < 1 || sampling_steps < 1 || sampling_steps > train_steps) {
    throw std::invalid_argument("DDPM schedule: need 1 <= sampling_steps (" +
                                std::to_string(sampling_steps) + ") <= train_steps (" +
                                std::to_string(train_steps) + ")");
  }
  if (!(clip_x0 >= 0) || !std::isfinite(clip_x0)) {
    throw std::invalid_argument("DDPM schedule: clip_x0 must be >= 0, not " +
                                std::to_string(clip_x0));
  }
  const auto alpha_bar = [](double t) {
    const double c = std::cos((t + 0.008) / 1.008 * M_PI / 2);
    return c * c;
  };
  DdpmSchedule s;
  s.clip_x0 = clip_x0;
  for (int i = 0; i < train_steps; ++i) {
    const double t1 = static_cast<double>(i) / train_steps;
    const double t2 = static_cast<double>(i + 1) / train_steps;
    s.base_betas.push_back(std::min(1 - alpha_bar(t2) / alpha_bar(t1), 0.999));
  }
  // SpacedDiffusion: betas recomputed from the base alphas_cumprod at the kept steps.
  s.timestep_map = SpaceTimesteps(train_steps, sampling_steps);
  double cumprod = 1.0, last = 1.0;
  size_t kept = 0;
  for (int i = 0; i < train_steps; ++i) {
    cumprod *= 1.0 - s.base_betas[i];
    if (kept < s.timestep_map.size() && s.timestep_map[kept] == i) {
      s.betas.push_back(1 - cumprod / last);
      last = cumprod;
      ++kept;
    }
  }
  const size_t n = s.betas.size();
  double product = 1.0;
  for (size_t i = 0; i < n; ++i) {
    product *= 1.0 - s.betas[i];
    s.alphas_cumprod.push_back(product);
  }
  for (size_t i = 0; i < n; ++i) {
    const double ac = s.alphas_cumprod[i];
    const double prev = i == 0 ? 1.0 : s.alphas_cumprod[i - 1];
    s.alphas_cumprod_prev.push_back(prev);
    s.sqrt_alphas_cumprod.push_back(std::sqrt(ac));
    s.sqrt_one_minus_alphas_cumprod.push_back(std::sqrt(1.0 - ac));
    s.sqrt_recip_alphas_cumprod.push_back(std::sqrt(1.0 / ac));
    s.sqrt_recipm1_alphas_cumprod.push_back(std::sqrt(1.0 / ac - 1));
    s.posterior_variance.push_back(s.betas[i] * (1.0 - prev) / (1.0 - ac));
    s.posterior_mean_coef1.push_back(s.betas[i] * std::sqrt(prev) / (1.0 - ac));
    s.posterior_mean_coef2.push_back((1.0 - prev) * std::sqrt(1.0 - s.betas[i]) / (1.0 - ac));
  }
  for (size_t i = 0; i < n; ++i) {
    // log(append(posterior_variance[1], posterior_variance[1:])); a 1-step schedule has none.
    const size_t from = (i == 0 && n > 1) ? 1 : i;
    s.posterior_log_variance_clipped.push_back(std::log(s.posterior_variance[from]));
  }
  return s;
}

DdpmStepCoefficients StepCoefficients(const DdpmSchedule& schedule, int step) {
  if (step < 0 || step >= schedule.steps()) {
    throw std::out_of_range("DDPM step " + std::to_string(step) + " outside [0, " +
                            std::to_string(schedule.steps()) + ")");
  }
  DdpmStepCoefficients c;
  c.sqrt_recip_alphas_cumprod = static_cast<float>(schedule.sqrt_recip_alphas_cumprod[step]);
  c.sqrt_recipm1_alphas_cumprod = static_cast<float>(schedule.sqrt_recipm1_alphas_cumprod[step]);
  c.posterior_mean_coef1 = static_cast<float>(schedule.posterior_mean_coef1[step]);
  c.posterior_mean_coef2 = static_cast<float>(schedule.posterior_mean_coef2[step]);
  c.variance = static_cast<float>(schedule.posterior_variance[step]);
  c.log_variance = static_cast<float>(schedule.posterior_log_variance_clipped[step]);
  c.add_noise = step != 0;
  c.clip_x0 = schedule.clip_x0;
  return c;
}

void DdpmMean(const DdpmStepCoefficients& c, const float* x, const float* eps, int n, float* mean,
              float* pred_xstart) {
  for (int i = 0; i < n; ++i) {
    const float a = c.sqrt_recip_alphas_cumprod * x[i];
    const float b = c.sqrt_recipm1_alphas_cumprod * eps[i];
    float x0 = a - b;
    if (c.clip_x0 > 0) x0 = std::clamp(x0, -c.clip_x0, c.clip_x0);
    if (pred_xstart) pred_xstart[i] = x0;
    if (mean) {
      const float m1 = c.posterior_mean_coef1 * x0;
      const float m2 = c.posterior_mean_coef2 * x[i];
      mean[i] = m1 + m2;
    }
  }
}

void DdpmAddNoise(const DdpmStepCoefficients& c, const float* mean, const float* noise,
                  float temperature, int n, float* out) {
  const float mask = c.add_noise ? 1.0f : 0.0f;
  const float sigma = std::exp(0.5f * c.log_variance);
  const float scale = mask * sigma;
  for (int i = 0; i < n; ++i) {
    const float scaled = scale * noise[i];
    out[i] = mean[i] + scaled * temperature;
  }
}

}  // namespace kinema::model
