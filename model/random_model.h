// Models with random weights, at any size: for tests, benchmarks and trying the pipeline before
// any trained weights exist.
//
// The weights are drawn the way the parity fixtures' are (N(0, 1/fan_in) matrices, small
// biases, norm scales near 1, the attention scale at its initial value, the latent embedding
// 1000x smaller), so activations stay in the range of a real model. Such a model produces
// motion-shaped noise: it never comes near its end latent.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/checkpoint/state_dict.h"
#include "model/model_config.h"

namespace kinema::model {

// The sizes of the parity fixtures (../shared/fixtures/parity_a), named "random-small": a model
// that is written and runs in a moment (kinema_generation --write-random-model, benchmarks).
ModelConfig SmallRandomModelConfig();

// Random tensors for every entry of `expected`, deterministic in `seed`.
StateDict RandomWeights(const std::vector<ExpectedTensor>& expected, const ModelConfig& config,
                        uint64_t seed);

struct RandomModelOptions {
  uint64_t seed = 1;
  // Prompts the model's embedding table knows (the empty prompt is always added). Each gets a
  // random feature derived from the seed and the prompt's position in this list.
  std::vector<std::string> prompts;
  // Per-channel standard deviation of the normalisation statistics (mean 0): the de-normalised
  // frames are the model's outputs times this. Small values give small, smooth-ish motion.
  float feature_std = 1.0f;
};

// Writes a complete model to `dir` (created if needed): model.safetensors (TAE and AR weights),
// mean.npy, std.npy, end_latent.npy, text_embeddings.json and model.yaml, a config file that
// LoadModelBundle reads. Returns the path of model.yaml. Throws msgs::ConfigError for a bad config
// and std::runtime_error on I/O failure.
std::string WriteRandomModel(const ModelConfig& config, const std::string& dir,
                             const RandomModelOptions& options);

// The YAML text of a config file for `config` with the given files and text encoder (paths
// written as given; LoadModelBundle resolves relative ones against the file's folder).
std::string ModelConfigYaml(const ModelConfig& config, const ModelFiles& files,
                            const TextEncoderConfig& text_encoder);

}  // namespace kinema::model
