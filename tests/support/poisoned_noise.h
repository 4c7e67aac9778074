// A NoiseSource of standard normal draws (SeededNoise) except that call `poison` (1-based)
// returns NaN in its first value: the real code path by which a stream's sampling fails.
#pragma once

#include <cstdint>
#include <limits>

#include "model/sampling/noise.h"

namespace kinema::model::testing {

class PoisonedNoise final : public NoiseSource {
 public:
  PoisonedNoise(uint64_t seed, int poison) : inner_(seed), poison_(poison) {}
  void Normal(float* out, int n) override {
    inner_.Normal(out, n);
    if (++calls_ == poison_) out[0] = std::numeric_limits<float>::quiet_NaN();
  }

 private:
  SeededNoise inner_;
  int poison_;
  int calls_ = 0;
};

}  // namespace kinema::model::testing
