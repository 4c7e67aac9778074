#include "model/sampling/noise.h"

#include <cmath>
#include <string>

namespace kinema::model {

double SeededNoise::Uniform() {
  // 53 random bits, shifted off zero.
  return (static_cast<double>(engine_() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

void SeededNoise::Normal(float* out, int n) {
  for (int i = 0; i < n; ++i) {
    if (have_spare_) {
      out[i] = static_cast<float>(spare_);
      have_spare_ = false;
      continue;
    }
    const double radius = std::sqrt(-2.0 * std::log(Uniform()));
    const double angle = 2.0 * M_PI * Uniform();
    out[i] = static_cast<float>(radius * std::cos(angle));
    spare_ = radius * std::sin(angle);
    have_spare_ = true;
  }
}

ReplayNoise::ReplayNoise(std::vector<float> draws, std::vector<int64_t> offsets)
    : draws_(std::move(draws)), offsets_(std::move(offsets)) {}

void ReplayNoise::Normal(float* out, int n) {
  int64_t at = cursor_;
  if (!offsets_.empty()) {
    if (calls_ >= static_cast<int64_t>(offsets_.size())) {
      throw std::out_of_range("ReplayNoise: call " + std::to_string(calls_ + 1) + " but only " +
                              std::to_string(offsets_.size()) + " were recorded");
    }
    at = offsets_[calls_];
  }
  if (at < 0 || n < 0 || at + n > static_cast<int64_t>(draws_.size())) {
    throw std::out_of_range("ReplayNoise: call " + std::to_string(calls_ + 1) + " reads [" +
                            std::to_string(at) + ", " + std::to_string(at + n) + ") of " +
                            std::to_string(draws_.size()) + " recorded values");
  }
  for (int i = 0; i < n; ++i) out[i] = draws_[at + i];
  cursor_ = at + n;
  ++calls_;
}

}  // namespace kinema::model
