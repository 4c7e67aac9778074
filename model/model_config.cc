#include "model/model_config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "msgs/runtime/config.h"

namespace kinema::model {
namespace {

using msgs::Config;
using msgs::ConfigError;

constexpr char kFormat[] = "kinema-model-config";
constexpr int kVersion = 1;

void Require(bool ok, const std::string& field, const std::string& what, double value) {
  if (!ok) {
    std::ostringstream out;
    out << "model config: " << field << " " << what << ", got " << value;
    throw ConfigError(out.str());
  }
}

// Reads `key` of the config into `value` when present (the key is `section.name`).
void Read(const Config& config, const std::string& key, int* value) {
  *value = static_cast<int>(config.GetInt(key, *value));
}
void Read(const Config& config, const std::string& key, float* value) {
  *value = static_cast<float>(config.GetDouble(key, *value));
}
void Read(const Config& config, const std::string& key, double* value) {
  *value = config.GetDouble(key, *value);
}
void Read(const Config& config, const std::string& key, std::string* value) {
  *value = config.GetString(key, *value);
}
int RequiredInt(const Config& config, const std::string& key) {
  return static_cast<int>(config.GetInt(key));
}

void CheckFormat(const Config& config) {
  const std::string format = config.GetString("format", "");
  if (format != kFormat) {
    throw ConfigError(config.source() + ": 'format' must be '" + kFormat + "', found '" + format +
                      "'");
  }
  const int64_t version = config.GetInt("version");
  if (version != kVersion) {
    throw ConfigError(config.source() + ": config version " + std::to_string(version) +
                      " is not supported; this build reads version " + std::to_string(kVersion));
  }
}

TaeConfig ReadTae(const Config& config) {
  config.CheckKnownKeys("tae", {"frame_dim", "width", "down_t", "stride_t", "depth",
                                "dilation_growth_rate", "latent_dim", "logvar_clamp"});
  TaeConfig tae;
  tae.frame_dim = RequiredInt(config, "tae.frame_dim");
  tae.width = RequiredInt(config, "tae.width");
  tae.down_t = RequiredInt(config, "tae.down_t");
  tae.stride_t = RequiredInt(config, "tae.stride_t");
  tae.depth = RequiredInt(config, "tae.depth");
  tae.dilation_growth_rate = RequiredInt(config, "tae.dilation_growth_rate");
  tae.latent_dim = RequiredInt(config, "tae.latent_dim");
  if (config.Has("tae.logvar_clamp")) {
    const std::vector<double> clamp = config.GetDoubleList("tae.logvar_clamp", {});
    if (clamp.size() != 2) {
      throw ConfigError(config.source() + ": tae.logvar_clamp: expected [low, high], found " +
                        std::to_string(clamp.size()) + " numbers");
    }
    tae.logvar_min = static_cast<float>(clamp[0]);
    tae.logvar_max = static_cast<float>(clamp[1]);
  }
  return tae;
}

TransformerConfig ReadTransformer(const Config& config) {
  config.CheckKnownKeys("transformer",
                        {"block_size", "layers", "heads", "embed_dim", "text_dim", "mlp_hidden",
                         "rope_base", "norm_eps", "window_latents", "append_context_latents"});
  TransformerConfig t;
  t.block_size = RequiredInt(config, "transformer.block_size");
  t.layers = RequiredInt(config, "transformer.layers");
  t.heads = RequiredInt(config, "transformer.heads");
  t.embed_dim = RequiredInt(config, "transformer.embed_dim");
  t.text_dim = RequiredInt(config, "transformer.text_dim");
  Read(config, "transformer.mlp_hidden", &t.mlp_hidden);
  Read(config, "transformer.rope_base", &t.rope_base);
  Read(config, "transformer.norm_eps", &t.norm_eps);
  Read(config, "transformer.window_latents", &t.window_latents);
  Read(config, "transformer.append_context_latents", &t.append_context_latents);
  return t;
}

HeadConfig ReadHead(const Config& config) {
  config.CheckKnownKeys("head", {"width", "blocks", "frequency_dim"});
  HeadConfig head;
  head.width = RequiredInt(config, "head.width");
  head.blocks = RequiredInt(config, "head.blocks");
  Read(config, "head.frequency_dim", &head.frequency_dim);
  return head;
}

DiffusionConfig ReadDiffusion(const Config& config) {
  config.CheckKnownKeys("diffusion",
                        {"train_steps", "sampling_steps", "sampler", "schedule", "clip_x0"});
  DiffusionConfig d;
  d.train_steps = RequiredInt(config, "diffusion.train_steps");
  d.sampling_steps = d.train_steps;
  Read(config, "diffusion.sampling_steps", &d.sampling_steps);
  Read(config, "diffusion.schedule", &d.schedule);
  try {
    d.sampler =
        ParseSamplingMethod(config.GetString("diffusion.sampler", SamplingMethodName(d.sampler)));
  } catch (const std::invalid_argument& e) {
    throw ConfigError(config.source() + ": diffusion.sampler: " + std::string(e.what()));
  }
  Read(config, "diffusion.clip_x0", &d.clip_x0);
  return d;
}

PrecisionConfig ReadPrecision(const Config& config) {
  config.CheckKnownKeys("precision", {"transformer", "head", "head_modulation"});
  PrecisionConfig p;
  for (const auto& [key, field] :
       {std::pair{"transformer", &p.transformer}, std::pair{"head", &p.head},
        std::pair{"head_modulation", &p.head_modulation}}) {
    const std::string name = std::string("precision.") + key;
    try {
      *field = kernels::ParseWeightPrecision(
          config.GetString(name, kernels::WeightPrecisionName(*field)));
    } catch (const std::invalid_argument& e) {
      throw ConfigError(config.source() + ": " + name + ": " + e.what());
    }
  }
  return p;
}

SamplingConfig ReadSampling(const Config& config) {
  config.CheckKnownKeys("sampling", {"cfg_scale", "temperature", "end_threshold", "max_latents",
                                     "append_contrast_latents", "append_min_latents"});
  SamplingConfig s;
  Read(config, "sampling.cfg_scale", &s.cfg_scale);
  Read(config, "sampling.temperature", &s.temperature);
  Read(config, "sampling.end_threshold", &s.end_threshold);
  Read(config, "sampling.max_latents", &s.max_latents);
  Read(config, "sampling.append_contrast_latents", &s.append_contrast_latents);
  Read(config, "sampling.append_min_latents", &s.append_min_latents);
  return s;
}

ModelFiles ReadFiles(const Config& config) {
  config.CheckKnownKeys("files",
                        {"tae_weights", "transformer_weights", "mean", "std", "end_latent"});
  ModelFiles f;
  Read(config, "files.tae_weights", &f.tae_weights);
  Read(config, "files.transformer_weights", &f.transformer_weights);
  Read(config, "files.mean", &f.mean);
  Read(config, "files.std", &f.std);
  Read(config, "files.end_latent", &f.end_latent);
  return f;
}

TextEncoderConfig ReadTextEncoder(const Config& config) {
  config.CheckKnownKeys("text_encoder", {"kind", "path", "cache", "threads"});
  TextEncoderConfig t;
  Read(config, "text_encoder.kind", &t.kind);
  Read(config, "text_encoder.path", &t.path);
  Read(config, "text_encoder.cache", &t.cache);
  t.threads = static_cast<int>(config.GetInt("text_encoder.threads", t.threads));
  if (t.threads < 0) {
    throw ConfigError(config.source() +
                      ": text_encoder.threads must be >= 0 (0 = all cores), got " +
                      std::to_string(t.threads));
  }
  return t;
}

}  // namespace

int TransformerConfig::ResolvedMlpHidden() const {
  if (mlp_hidden > 0) return mlp_hidden;
  const int n = static_cast<int>(2 * (4 * embed_dim) / 3);
  return ((n - 1) / 256) * 256 + 256;
}

void ModelConfig::Validate() const {
  Require(tae.frame_dim > 0, "tae.frame_dim", "must be positive", tae.frame_dim);
  Require(tae.width > 0, "tae.width", "must be positive", tae.width);
  Require(tae.down_t >= 0 && tae.down_t <= 8, "tae.down_t", "must be in [0, 8]", tae.down_t);
  Require(tae.stride_t == 2, "tae.stride_t", "must be 2 (the decoder upsamples by 2)",
          tae.stride_t);
  Require(tae.depth > 0, "tae.depth", "must be positive", tae.depth);
  Require(tae.dilation_growth_rate > 0, "tae.dilation_growth_rate", "must be positive",
          tae.dilation_growth_rate);
  Require(tae.latent_dim > 0, "tae.latent_dim", "must be positive", tae.latent_dim);
  Require(tae.logvar_min <= tae.logvar_max, "tae.logvar_clamp", "needs low <= high",
          tae.logvar_min);
  const TransformerConfig& t = transformer;
  Require(t.block_size >= 2, "transformer.block_size", "must be at least 2", t.block_size);
  Require(t.layers > 0, "transformer.layers", "must be positive", t.layers);
  Require(t.heads > 0, "transformer.heads", "must be positive", t.heads);
  Require(t.embed_dim > 0 && t.embed_dim % t.heads == 0, "transformer.embed_dim",
          "must be a positive multiple of transformer.heads (" + std::to_string(t.heads) + ")",
          t.embed_dim);
  Require(t.head_size() % 2 == 0, "transformer.embed_dim / heads",
          "must be even (RoPE rotates channel pairs)", t.head_size());
  Require(t.text_dim > 0, "transformer.text_dim", "must be positive", t.text_dim);
  Require(t.mlp_hidden >= 0, "transformer.mlp_hidden", "must be >= 0 (0 = derived)", t.mlp_hidden);
  Require(t.rope_base > 1, "transformer.rope_base", "must be > 1", t.rope_base);
  Require(t.norm_eps > 0, "transformer.norm_eps", "must be positive", t.norm_eps);
  Require(t.window_latents >= 0 && t.window_latents <= t.block_size - 1,
          "transformer.window_latents",
          "must be in [0, block_size - 1 = " + std::to_string(t.block_size - 1) + "] (0: all)",
          t.window_latents);
  Require(t.append_context_latents >= 0 && t.append_context_latents <= t.ResolvedWindowLatents(),
          "transformer.append_context_latents",
          "must be in [0, the window = " + std::to_string(t.ResolvedWindowLatents()) + "] (0: all)",
          t.append_context_latents);
  Require(head.width > 0, "head.width", "must be positive", head.width);
  Require(head.blocks > 0, "head.blocks", "must be positive", head.blocks);
  Require(head.frequency_dim > 0 && head.frequency_dim % 2 == 0, "head.frequency_dim",
          "must be positive and even", head.frequency_dim);
  Require(diffusion.train_steps > 0, "diffusion.train_steps", "must be positive",
          diffusion.train_steps);
  Require(diffusion.sampling_steps > 0 && diffusion.sampling_steps <= diffusion.train_steps,
          "diffusion.sampling_steps",
          "must be in [1, train_steps = " + std::to_string(diffusion.train_steps) + "]",
          diffusion.sampling_steps);
  Require(std::isfinite(diffusion.clip_x0) && diffusion.clip_x0 >= 0, "diffusion.clip_x0",
          "must be >= 0 (0: no clipping)", diffusion.clip_x0);
  if (diffusion.schedule != "cosine") {
    throw ConfigError("model config: diffusion.schedule '" + diffusion.schedule +
                      "' is not supported (supported: cosine)");
  }
  Require(sampling.temperature >= 0, "sampling.temperature", "must be >= 0", sampling.temperature);
  Require(sampling.max_latents >= 0, "sampling.max_latents", "must be >= 0", sampling.max_latents);
  Require(sampling.append_contrast_latents >= 0, "sampling.append_contrast_latents",
          "must be >= 0 (0: none)", sampling.append_contrast_latents);
  Require(sampling.append_min_latents >= 0, "sampling.append_min_latents", "must be >= 0 (0: none)",
          sampling.append_min_latents);
}

ModelBundle ParseModelBundle(const std::string& yaml_text, const std::string& source) {
  const Config config = Config::Parse(yaml_text, source);
  config.CheckKnownKeys("", {"format", "version", "name", "tae", "transformer", "head", "diffusion",
                             "precision", "files", "text_encoder", "sampling"});
  CheckFormat(config);
  ModelBundle bundle;
  ModelConfig& c = bundle.config;
  c.name = config.GetString("name", "");
  c.tae = ReadTae(config);
  c.transformer = ReadTransformer(config);
  c.head = ReadHead(config);
  c.diffusion = ReadDiffusion(config);
  c.precision = ReadPrecision(config);
  c.sampling = ReadSampling(config);
  bundle.files = ReadFiles(config);
  bundle.text_encoder = ReadTextEncoder(config);
  try {
    c.Validate();
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
  return bundle;
}

ModelBundle LoadModelBundle(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the model config");
  std::ostringstream text;
  text << in.rdbuf();
  ModelBundle bundle = ParseModelBundle(text.str(), path);
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  for (std::string* file : {&bundle.files.tae_weights, &bundle.files.transformer_weights,
                            &bundle.files.mean, &bundle.files.std, &bundle.files.end_latent,
                            &bundle.text_encoder.path, &bundle.text_encoder.cache}) {
    if (!file->empty() && std::filesystem::path(*file).is_relative()) {
      *file = (folder / *file).lexically_normal().string();
    }
  }
  return bundle;
}

}  // namespace kinema::model
