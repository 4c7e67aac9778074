// A random number generator whose output is specified bit for bit, for data that must be
// byte-identical for the same seed on every standard library.
//
// std::mt19937_64 is specified by the C++ standard (its 10000th output for the default seed is
// fixed), but std::uniform_real_distribution and std::normal_distribution are not: libstdc++ and
// libc++ turn the same engine output into different numbers. The transforms here are our own:
//   Uniform():  the top 53 bits of one engine output, times 2^-53, in [0, 1);
//   UniformInt(n): rejection sampling on one 64-bit output at a time (no modulo bias);
//   Normal():   Box-Muller on two Uniform() draws (the cosine branch only, no cached value).
// Normal() calls std::log, std::sqrt and std::cos, so its last bits follow the platform's libm;
// the engine and the uniform transforms are exact everywhere.
//
// Not thread-safe: one Rng per thread (ForStream gives independent streams, e.g. one per clip).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

namespace kinema::model {

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}

  // An independent stream for item `index` of a run seeded with `seed`: the engine is seeded with
  // SplitMix64(seed ^ SplitMix64(index)), so neighbouring indices give unrelated sequences and the
  // stream of item i does not depend on how many items were drawn before it (parallel-safe).
  static Rng ForStream(uint64_t seed, uint64_t index);

  // The SplitMix64 finaliser (Steele, Lea & Flood 2014), a bijective 64-bit mixer.
  static uint64_t SplitMix64(uint64_t x);

  uint64_t NextU64() { return engine_(); }
  double Uniform();                           // [0, 1)
  double Uniform(double lo, double hi);       // [lo, hi)
  int UniformInt(int n);                      // [0, n); n >= 1
  int UniformInt(int lo, int hi);             // [lo, hi] inclusive
  bool Bernoulli(double p);                   // true with probability p
  double Normal(double mean, double stddev);  // Gaussian
  // Gaussian clamped to [lo, hi] (redrawn up to 8 times, then clamped): for parameters that must
  // stay in a physical range.
  double TruncatedNormal(double mean, double stddev, double lo, double hi);
  // +1 or -1 with equal probability.
  double Sign() { return Bernoulli(0.5) ? 1.0 : -1.0; }

  template <typename T>
  const T& Choice(const std::vector<T>& items) {
    return items[static_cast<size_t>(UniformInt(static_cast<int>(items.size())))];
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace kinema::model
