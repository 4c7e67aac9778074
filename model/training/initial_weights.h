// Initial weights of a model about to be trained, deterministic in a seed. Plain C++.
#pragma once

#include <cstdint>

#include "model/checkpoint/state_dict.h"
#include "model/model_config.h"

namespace kinema::model::training {

// Every TAE tensor (keys tae.*): convolution and linear weights N(0, 1/fan_in), biases 0.
StateDict InitialTaeWeights(const ModelConfig& config, uint64_t seed);

// Every AR tensor (transformer.*, out_proj.*, diff_loss.net.*): linear weights N(0, 1/fan_in),
// biases 0, norm scales 1, each attention scale log2(B^2 - B) (float32), and the diffusion head's
// adaLN modulations and final linear layer zero, so that each head block starts as the identity
// (as DiT-style heads are initialised).
StateDict InitialArWeights(const ModelConfig& config, uint64_t seed);

}  // namespace kinema::model::training
