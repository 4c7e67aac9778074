#include "model/training/initial_weights.h"

#include <cmath>

#include "model/sampling/noise.h"
#include "model/torch/motionstreamer.h"
#include "msgs/strings.h"

namespace kinema::model::training {
namespace {

StateDict Initialise(const std::vector<ExpectedTensor>& expected, const ModelConfig& config,
                     uint64_t seed) {
  StateDict out;
  SeededNoise noise(seed);
  for (const ExpectedTensor& e : expected) {
    int64_t numel = 1;
    for (int64_t d : e.shape) numel *= d;
    std::vector<float> v(static_cast<size_t>(numel), 0.0f);
    if (msgs::EndsWith(e.name, "attn.scale")) {
      const double b = config.transformer.block_size;
      v[0] = static_cast<float>(std::log2(b * b - b));
    } else if (msgs::EndsWith(e.name, ".scale") || msgs::EndsWith(e.name, "in_ln.weight")) {
      std::fill(v.begin(), v.end(), 1.0f);
    } else if (e.shape.size() >= 2 && !msgs::Contains(e.name, "adaLN_modulation") &&
               !msgs::Contains(e.name, "final_layer.linear")) {
      noise.Normal(v.data(), static_cast<int>(numel));
      const float gain = 1.0f / std::sqrt(static_cast<float>(numel / e.shape[0]));
      for (float& x : v) x *= gain;
    }  // biases, adaLN and the head's final layer stay 0
    out.emplace(e.name, TensorData::FromFloats(e.shape, v));
  }
  return out;
}

}  // namespace

StateDict InitialTaeWeights(const ModelConfig& config, uint64_t seed) {
  return Initialise(MotionStreamer::ExpectedTaeWeights(config), config, seed);
}

StateDict InitialArWeights(const ModelConfig& config, uint64_t seed) {
  return Initialise(MotionStreamer::ExpectedTransformerWeights(config), config, seed);
}

}  // namespace kinema::model::training
