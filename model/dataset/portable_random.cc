#include "model/dataset/portable_random.h"

#include <cmath>

namespace kinema::model {

uint64_t Rng::SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

Rng Rng::ForStream(uint64_t seed, uint64_t index) {
  return Rng(SplitMix64(seed ^ SplitMix64(index)));
}

double Rng::Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Rng::Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

int Rng::UniformInt(int n) {
  if (n <= 1) return 0;
  const uint64_t range = static_cast<uint64_t>(n);
  // Largest multiple of `range` that fits: draws at or above it are rejected (no modulo bias).
  const uint64_t limit = UINT64_MAX - UINT64_MAX % range;
  uint64_t x = engine_();
  while (x >= limit) x = engine_();
  return static_cast<int>(x % range);
}

int Rng::UniformInt(int lo, int hi) { return lo + UniformInt(hi - lo + 1); }

bool Rng::Bernoulli(double p) { return Uniform() < p; }

double Rng::Normal(double mean, double stddev) {
  // Box-Muller, cosine branch; 1 - Uniform() is in (0, 1], so the log is finite.
  const double u1 = 1.0 - Uniform();
  const double u2 = Uniform();
  return mean + stddev * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

double Rng::TruncatedNormal(double mean, double stddev, double lo, double hi) {
  for (int attempt = 0; attempt < 8; ++attempt) {
    const double x = Normal(mean, stddev);
    if (x >= lo && x <= hi) return x;
  }
  return std::fmin(std::fmax(mean, lo), hi);
}

}  // namespace kinema::model
