#include "model/latent_sampler.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace kinema::model {

void DdpmSampler::Sample(Denoiser& denoiser, const float* cond, const float* uncond,
                         const SampleSettings& settings, NoiseSource& noise, float* latent,
                         SamplerTrace* trace) const {
  const int n = denoiser.latent_dim();
  const int steps = schedule_.steps();
  const bool guided = uncond != nullptr && settings.cfg_scale != 1.0f;
  denoiser.SetConditions(cond, guided ? uncond : nullptr);
  // Fixed-size scratch on the stack for the usual latent sizes, no allocation per step.
  constexpr int kInline = 64;
  float inline_buffer[5 * kInline];
  std::vector<float> heap;
  float* buffer = inline_buffer;
  if (n > kInline) {
    heap.resize(5 * static_cast<size_t>(n));
    buffer = heap.data();
  }
  float* x = buffer;
  float* eps_c = buffer + n;
  float* eps_u = buffer + 2 * n;
  float* eps = buffer + 3 * n;
  float* draw = buffer + 4 * n;
  if (trace) {
    trace->x.resize(static_cast<size_t>(steps) * n);
    trace->eps.resize(static_cast<size_t>(steps) * n);
    trace->sample.resize(static_cast<size_t>(steps) * n);
  }

  noise.Normal(x, n);  // x_T; temperature does not scale it
  for (int s = 0; s < steps; ++s) {
    const int step = steps - 1 - s;
    denoiser.PredictNoise(step, x, eps_c, guided ? eps_u : nullptr);
    if (guided) {
      for (int i = 0; i < n; ++i) {
        const float difference = eps_c[i] - eps_u[i];
        eps[i] = eps_u[i] + settings.cfg_scale * difference;
      }
    } else {
      std::copy(eps_c, eps_c + n, eps);
    }
    if (trace) {
      std::copy(x, x + n, trace->x.begin() + static_cast<size_t>(s) * n);
      std::copy(eps, eps + n, trace->eps.begin() + static_cast<size_t>(s) * n);
    }
    const DdpmStepCoefficients c = StepCoefficients(schedule_, step);
    DdpmMean(c, x, eps, n, x, nullptr);  // x <- mean (each element reads its own x first)
    noise.Normal(draw, n);
    DdpmAddNoise(c, x, draw, settings.temperature, n, x);
    if (trace) std::copy(x, x + n, trace->sample.begin() + static_cast<size_t>(s) * n);
  }
  std::copy(x, x + n, latent);
}

void DdpmSampler::SampleBatch(BatchDenoiser& denoiser, const std::vector<BatchItem>& items) const {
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
  std::vector<float> buffer(4 * rows + n);  // once per batch of latents, not per step
  float* x = buffer.data();
  float* eps_c = x + rows;
  float* eps_u = eps_c + rows;
  float* eps = eps_u + rows;
  float* draw = eps + rows;

  for (int b = 0; b < count; ++b) items[b].noise->Normal(x + static_cast<size_t>(b) * n, n);
  for (int s = 0; s < steps; ++s) {
    const int step = steps - 1 - s;
    denoiser.PredictNoise(step, x, eps_c, eps_u);
    const DdpmStepCoefficients c = StepCoefficients(schedule_, step);
    for (int b = 0; b < count; ++b) {  // each item exactly as Sample() computes it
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
      DdpmMean(c, xb, eb, n, xb, nullptr);
      item.noise->Normal(draw, n);
      DdpmAddNoise(c, xb, draw, item.settings.temperature, n, xb);
      if (item.trace)
        std::copy(xb, xb + n, item.trace->sample.begin() + static_cast<size_t>(s) * n);
    }
  }
  for (int b = 0; b < count; ++b) {
    std::copy(x + static_cast<size_t>(b) * n, x + static_cast<size_t>(b + 1) * n, items[b].latent);
  }
}

}  // namespace kinema::model
