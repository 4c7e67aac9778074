#include "model/random_model.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "model/checkpoint/safetensors.h"
#include "model/motion/npy.h"
#include "model/sampling/noise.h"
#include "model/text/text_encoder.h"
#include "model/torch/motionstreamer.h"
#include "msgs/strings.h"

namespace kinema::model {
namespace {

std::vector<float> Normal(size_t n, uint64_t seed, float scale) {
  std::vector<float> v(n);
  SeededNoise(seed).Normal(v.data(), static_cast<int>(n));
  for (float& x : v) x *= scale;
  return v;
}

}  // namespace

ModelConfig SmallRandomModelConfig() {
  ModelConfig c;
  c.name = "random-small";
  c.tae.width = 64;
  c.transformer.layers = 2;
  c.transformer.heads = 4;
  c.transformer.embed_dim = 64;
  c.transformer.mlp_hidden = 256;
  c.head.width = 96;
  c.head.blocks = 3;
  return c;
}

StateDict RandomWeights(const std::vector<ExpectedTensor>& expected, const ModelConfig& config,
                        uint64_t seed) {
  StateDict out;
  for (const ExpectedTensor& e : expected) {
    int64_t numel = 1;
    for (int64_t d : e.shape) numel *= d;
    if (msgs::EndsWith(e.name, "attn.scale")) {  // a float64 scalar, initialised to log2(b^2 - b)
      const double b = config.transformer.block_size;
      const double scale = std::log2(b * b - b);
      std::vector<uint8_t> bytes(sizeof(scale));
      std::memcpy(bytes.data(), &scale, sizeof(scale));
      out.emplace(e.name, TensorData(DType::kFloat64, {}, bytes));
      continue;
    }
    std::vector<float> v;
    if (msgs::EndsWith(e.name, ".scale") || msgs::EndsWith(e.name, "in_ln.weight")) {
      v = Normal(numel, ++seed, 0.1f);
      for (float& x : v) x += 1.0f;
    } else if (e.shape.size() == 1) {
      v = Normal(numel, ++seed, 0.05f);
    } else {
      const int64_t fan_in = numel / e.shape[0];
      float gain = 1.0f / std::sqrt(static_cast<float>(fan_in));
      if (e.name == "transformer.wte.weight") gain *= 1e-3f;
      v = Normal(numel, ++seed, gain);
    }
    out.emplace(e.name, TensorData::FromFloats(e.shape, v));
  }
  return out;
}

std::string ModelConfigYaml(const ModelConfig& c, const ModelFiles& files,
                            const TextEncoderConfig& text_encoder) {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << "kinema-model-config";
  y << YAML::Key << "version" << YAML::Value << 1;
  y << YAML::Key << "name" << YAML::Value << c.name;
  y << YAML::Key << "tae" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "frame_dim" << YAML::Value << c.tae.frame_dim;
  y << YAML::Key << "width" << YAML::Value << c.tae.width;
  y << YAML::Key << "down_t" << YAML::Value << c.tae.down_t;
  y << YAML::Key << "stride_t" << YAML::Value << c.tae.stride_t;
  y << YAML::Key << "depth" << YAML::Value << c.tae.depth;
  y << YAML::Key << "dilation_growth_rate" << YAML::Value << c.tae.dilation_growth_rate;
  y << YAML::Key << "latent_dim" << YAML::Value << c.tae.latent_dim;
  y << YAML::Key << "logvar_clamp" << YAML::Value << YAML::Flow << YAML::BeginSeq
    << c.tae.logvar_min << c.tae.logvar_max << YAML::EndSeq;
  y << YAML::EndMap;
  y << YAML::Key << "transformer" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "block_size" << YAML::Value << c.transformer.block_size;
  y << YAML::Key << "layers" << YAML::Value << c.transformer.layers;
  y << YAML::Key << "heads" << YAML::Value << c.transformer.heads;
  y << YAML::Key << "embed_dim" << YAML::Value << c.transformer.embed_dim;
  y << YAML::Key << "text_dim" << YAML::Value << c.transformer.text_dim;
  y << YAML::Key << "mlp_hidden" << YAML::Value << c.transformer.mlp_hidden;
  y << YAML::Key << "rope_base" << YAML::Value << c.transformer.rope_base;
  y << YAML::Key << "norm_eps" << YAML::Value << c.transformer.norm_eps;
  if (c.transformer.window_latents > 0)
    y << YAML::Key << "window_latents" << YAML::Value << c.transformer.window_latents;
  if (c.transformer.append_context_latents > 0) {
    y << YAML::Key << "append_context_latents" << YAML::Value
      << c.transformer.append_context_latents;
  }
  y << YAML::EndMap;
  y << YAML::Key << "head" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "width" << YAML::Value << c.head.width;
  y << YAML::Key << "blocks" << YAML::Value << c.head.blocks;
  y << YAML::Key << "frequency_dim" << YAML::Value << c.head.frequency_dim;
  y << YAML::EndMap;
  y << YAML::Key << "diffusion" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "train_steps" << YAML::Value << c.diffusion.train_steps;
  y << YAML::Key << "sampling_steps" << YAML::Value << c.diffusion.sampling_steps;
  y << YAML::Key << "sampler" << YAML::Value << SamplingMethodName(c.diffusion.sampler);
  y << YAML::Key << "schedule" << YAML::Value << c.diffusion.schedule;
  if (c.diffusion.clip_x0 > 0) y << YAML::Key << "clip_x0" << YAML::Value << c.diffusion.clip_x0;
  y << YAML::EndMap;
  y << YAML::Key << "precision" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "transformer" << YAML::Value
    << kernels::WeightPrecisionName(c.precision.transformer);
  y << YAML::Key << "head" << YAML::Value << kernels::WeightPrecisionName(c.precision.head);
  y << YAML::Key << "head_modulation" << YAML::Value
    << kernels::WeightPrecisionName(c.precision.head_modulation);
  y << YAML::EndMap;
  y << YAML::Key << "sampling" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "cfg_scale" << YAML::Value << c.sampling.cfg_scale;
  y << YAML::Key << "temperature" << YAML::Value << c.sampling.temperature;
  y << YAML::Key << "end_threshold" << YAML::Value << c.sampling.end_threshold;
  y << YAML::Key << "max_latents" << YAML::Value << c.sampling.max_latents;
  if (c.sampling.append_contrast_latents > 0) {
    y << YAML::Key << "append_contrast_latents" << YAML::Value
      << c.sampling.append_contrast_latents;
  }
  if (c.sampling.append_min_latents > 0) {
    y << YAML::Key << "append_min_latents" << YAML::Value << c.sampling.append_min_latents;
  }
  y << YAML::EndMap;
  y << YAML::Key << "files" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "tae_weights" << YAML::Value << files.tae_weights;
  y << YAML::Key << "transformer_weights" << YAML::Value << files.transformer_weights;
  y << YAML::Key << "mean" << YAML::Value << files.mean;
  y << YAML::Key << "std" << YAML::Value << files.std;
  y << YAML::Key << "end_latent" << YAML::Value << files.end_latent;
  y << YAML::EndMap;
  y << YAML::Key << "text_encoder" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "kind" << YAML::Value << text_encoder.kind;
  y << YAML::Key << "path" << YAML::Value << text_encoder.path;
  if (!text_encoder.cache.empty()) y << YAML::Key << "cache" << YAML::Value << text_encoder.cache;
  if (text_encoder.threads > 0) y << YAML::Key << "threads" << YAML::Value << text_encoder.threads;
  y << YAML::EndMap;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

std::string WriteRandomModel(const ModelConfig& config, const std::string& dir,
                             const RandomModelOptions& options) {
  config.Validate();
  std::filesystem::create_directories(dir);
  const std::filesystem::path folder(dir);
  const uint64_t seed = options.seed;

  StateDict all = RandomWeights(MotionStreamer::ExpectedTaeWeights(config), config, seed * 1000);
  StateDict trans =
      RandomWeights(MotionStreamer::ExpectedTransformerWeights(config), config, seed * 1000 + 500);
  all.insert(trans.begin(), trans.end());
  WriteSafetensors((folder / "model.safetensors").string(), all, {{"format", "kinema-random"}});

  const int frame_dim = config.tae.frame_dim;
  WriteNpy((folder / "mean.npy").string(), {frame_dim}, std::vector<float>(frame_dim, 0.0f));
  WriteNpy((folder / "std.npy").string(), {frame_dim},
           std::vector<float>(frame_dim, options.feature_std));
  WriteNpy((folder / "end_latent.npy").string(), {1, config.tae.latent_dim},
           Normal(config.tae.latent_dim, seed + 7, 1.0f));

  // Sentence features of unit-ish norm, like sentence-T5's.
  const int text = config.transformer.text_dim;
  const float scale = 1.0f / std::sqrt(static_cast<float>(text));
  std::map<std::string, std::vector<float>> table = {{"", Normal(text, seed + 8, scale)}};
  for (size_t i = 0; i < options.prompts.size(); ++i) {
    table[options.prompts[i]] = Normal(text, seed + 100 + i, scale);
  }
  EmbeddingTable(std::move(table), text, "random").Save((folder / "text_embeddings.json").string());

  const ModelFiles files = {"model.safetensors", "model.safetensors", "mean.npy", "std.npy",
                            "end_latent.npy"};
  const std::string path = (folder / "model.yaml").string();
  std::ofstream out(path);
  out << "# A model with random weights (model/random_model.h): it moves, but not as asked.\n"
      << ModelConfigYaml(config, files, {"table", "text_embeddings.json"});
  if (!out) throw std::runtime_error(path + ": cannot write the model config");
  return path;
}

}  // namespace kinema::model
