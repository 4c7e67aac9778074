// Where the sampler's Gaussian noise comes from.
//
// A stream owns one NoiseSource and calls it from the stream's thread only. The DDPM sampler
// asks, per latent, for latent_dim values (the initial x_T) and then latent_dim values at every
// step, step 0 included (where they are masked), as the published sampler draws them: a
// recorded stream of draws therefore replays exactly (ReplayNoise).
#pragma once

#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

namespace kinema::model {

class NoiseSource {
 public:
  virtual ~NoiseSource() = default;
  // Writes `n` standard normal values to out[0..n).
  virtual void Normal(float* out, int n) = 0;
};

// Seeded standard normal draws (64-bit Mersenne Twister + Box-Muller): the same sequence for a
// seed on every platform.
class SeededNoise final : public NoiseSource {
 public:
  explicit SeededNoise(uint64_t seed) : engine_(seed) {}
  void Normal(float* out, int n) override;

 private:
  double Uniform();  // in (0, 1)
  std::mt19937_64 engine_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

// Replays recorded draws. Call k reads its n values at offsets[k] of `draws` (so a record that
// holds more values per call than are used, e.g. the reference's unused second row, replays by
// its offsets). Without offsets, calls read consecutive values.
// Normal() throws std::out_of_range when the record is exhausted.
class ReplayNoise final : public NoiseSource {
 public:
  explicit ReplayNoise(std::vector<float> draws, std::vector<int64_t> offsets = {});
  void Normal(float* out, int n) override;
  int64_t calls() const { return calls_; }

 private:
  std::vector<float> draws_;
  std::vector<int64_t> offsets_;
  int64_t calls_ = 0;
  int64_t cursor_ = 0;
};

}  // namespace kinema::model
