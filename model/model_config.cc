#include "model/model_config.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

namespace kinema::model {
namespace {

constexpr char kFormat[] = "kinema-model-config";
constexpr int kVersion = 1;

// Reads one mapping of the file. Keys outside `known` are reported first: they are usually
// typos of a required key.
class Section {
 public:
  Section(const YAML::Node& parent, const std::string& name, const std::string& source,
          bool required, std::set<std::string> known)
      : node_(parent[name]), name_(name), source_(source), known_(std::move(known)) {
    if (!node_.IsDefined() || node_.IsNull()) {
      if (required) Fail("", "the section is missing");
      return;
    }
    if (!node_.IsMap()) Fail("", "expected a mapping of keys to values");
    for (const auto& entry : node_) {
      const std::string key = entry.first.as<std::string>();
      if (!known_.count(key)) {
        std::string list;
        for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
        Fail(key, "is not a known key (known: " + list + ")");
      }
    }
  }

  template <typename T>
  void Get(const std::string& key, T* value, bool required) const {
    if (!Has(key)) {
      if (required) Fail(key, "is required");
      return;
    }
    try {
      *value = node_[key].as<T>();
    } catch (const YAML::Exception&) {
      Fail(key, "cannot be read as " + std::string(TypeName<T>()) + " (found '" +
                    YAML::Dump(node_[key]) + "')");
    }
  }

  void GetRange(const std::string& key, float* low, float* high) const {
    if (!Has(key)) return;
    std::vector<float> pair;
    try {
      pair = node_[key].as<std::vector<float>>();
    } catch (const YAML::Exception&) {
    }
    if (pair.size() != 2) Fail(key, "expected [low, high], found '" + YAML::Dump(node_[key]) + "'");
    *low = pair[0];
    *high = pair[1];
  }

 private:
  bool Has(const std::string& key) const {
    return node_.IsDefined() && node_.IsMap() && node_[key].IsDefined();
  }
  template <typename T>
  static const char* TypeName() {
    if constexpr (std::is_same_v<T, int>) return "an integer";
    if constexpr (std::is_same_v<T, float> || std::is_same_v<T, double>) return "a number";
    return "a string";
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw ConfigError(source_ + ": " + name_ + (key.empty() ? "" : "." + key) + " " + what);
  }

  const YAML::Node node_;
  std::string name_;
  const std::string& source_;
  std::set<std::string> known_;
};

void Require(bool ok, const std::string& field, const std::string& what, double value) {
  if (!ok) {
    std::ostringstream out;
    out << "model config: " << field << " " << what << ", got " << value;
    throw ConfigError(out.str());
  }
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
  YAML::Node loaded;
  try {
    loaded = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": not valid YAML: " + e.what());
  }
  const YAML::Node& root = loaded;
  if (!root.IsMap()) throw ConfigError(source + ": expected a YAML mapping at the top level");
  const auto top_string = [&](const char* key) {
    return root[key].IsDefined() && root[key].IsScalar() ? root[key].as<std::string>() : "";
  };
  if (top_string("format") != kFormat) {
    throw ConfigError(source + ": 'format' must be '" + kFormat + "', found '" +
                      top_string("format") + "'");
  }
  int version = 0;
  try {
    version = root["version"].as<int>();
  } catch (const YAML::Exception&) {
    throw ConfigError(source + ": 'version' is missing or not an integer");
  }
  if (version != kVersion) {
    throw ConfigError(source + ": config version " + std::to_string(version) +
                      " is not supported; this build reads version " + std::to_string(kVersion));
  }
  ModelBundle bundle;
  ModelConfig& c = bundle.config;
  c.name = top_string("name");
  const std::set<std::string> sections = {"format",      "version",      "name",      "tae",
                                          "transformer", "head",         "diffusion", "precision",
                                          "files",       "text_encoder", "sampling"};
  for (const auto& entry : root) {
    const std::string key = entry.first.as<std::string>();
    if (!sections.count(key)) throw ConfigError(source + ": '" + key + "' is not a known section");
  }

  Section tae(root, "tae", source, true,
              {"frame_dim", "width", "down_t", "stride_t", "depth", "dilation_growth_rate",
               "latent_dim", "logvar_clamp"});
  tae.Get("frame_dim", &c.tae.frame_dim, true);
  tae.Get("width", &c.tae.width, true);
  tae.Get("down_t", &c.tae.down_t, true);
  tae.Get("stride_t", &c.tae.stride_t, true);
  tae.Get("depth", &c.tae.depth, true);
  tae.Get("dilation_growth_rate", &c.tae.dilation_growth_rate, true);
  tae.Get("latent_dim", &c.tae.latent_dim, true);
  tae.GetRange("logvar_clamp", &c.tae.logvar_min, &c.tae.logvar_max);

  Section t(root, "transformer", source, true,
            {"block_size", "layers", "heads", "embed_dim", "text_dim", "mlp_hidden", "rope_base",
             "norm_eps", "window_latents", "append_context_latents"});
  t.Get("block_size", &c.transformer.block_size, true);
  t.Get("layers", &c.transformer.layers, true);
  t.Get("heads", &c.transformer.heads, true);
  t.Get("embed_dim", &c.transformer.embed_dim, true);
  t.Get("text_dim", &c.transformer.text_dim, true);
  t.Get("mlp_hidden", &c.transformer.mlp_hidden, false);
  t.Get("rope_base", &c.transformer.rope_base, false);
  t.Get("norm_eps", &c.transformer.norm_eps, false);
  t.Get("window_latents", &c.transformer.window_latents, false);
  t.Get("append_context_latents", &c.transformer.append_context_latents, false);

  Section head(root, "head", source, true, {"width", "blocks", "frequency_dim"});
  head.Get("width", &c.head.width, true);
  head.Get("blocks", &c.head.blocks, true);
  head.Get("frequency_dim", &c.head.frequency_dim, false);

  Section diffusion(root, "diffusion", source, true,
                    {"train_steps", "sampling_steps", "sampler", "schedule", "clip_x0"});
  diffusion.Get("train_steps", &c.diffusion.train_steps, true);
  c.diffusion.sampling_steps = c.diffusion.train_steps;
  diffusion.Get("sampling_steps", &c.diffusion.sampling_steps, false);
  diffusion.Get("schedule", &c.diffusion.schedule, false);
  std::string sampler = SamplingMethodName(c.diffusion.sampler);
  diffusion.Get("sampler", &sampler, false);
  try {
    c.diffusion.sampler = ParseSamplingMethod(sampler);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source + ": diffusion.sampler: " + std::string(e.what()));
  }
  diffusion.Get("clip_x0", &c.diffusion.clip_x0, false);

  Section precision(root, "precision", source, false, {"transformer", "head", "head_modulation"});
  for (const auto& [key, field] :
       {std::pair{"transformer", &c.precision.transformer}, std::pair{"head", &c.precision.head},
        std::pair{"head_modulation", &c.precision.head_modulation}}) {
    std::string name = kernels::WeightPrecisionName(*field);
    precision.Get(key, &name, false);
    try {
      *field = kernels::ParseWeightPrecision(name);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(source + ": precision." + key + ": " + e.what());
    }
  }

  Section sampling(root, "sampling", source, false,
                   {"cfg_scale", "temperature", "end_threshold", "max_latents",
                    "append_contrast_latents", "append_min_latents"});
  sampling.Get("cfg_scale", &c.sampling.cfg_scale, false);
  sampling.Get("temperature", &c.sampling.temperature, false);
  sampling.Get("end_threshold", &c.sampling.end_threshold, false);
  sampling.Get("max_latents", &c.sampling.max_latents, false);
  sampling.Get("append_contrast_latents", &c.sampling.append_contrast_latents, false);
  sampling.Get("append_min_latents", &c.sampling.append_min_latents, false);

  Section files(root, "files", source, false,
                {"tae_weights", "transformer_weights", "mean", "std", "end_latent"});
  files.Get("tae_weights", &bundle.files.tae_weights, false);
  files.Get("transformer_weights", &bundle.files.transformer_weights, false);
  files.Get("mean", &bundle.files.mean, false);
  files.Get("std", &bundle.files.std, false);
  files.Get("end_latent", &bundle.files.end_latent, false);

  Section text(root, "text_encoder", source, false, {"kind", "path"});
  text.Get("kind", &bundle.text_encoder.kind, false);
  text.Get("path", &bundle.text_encoder.path, false);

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
  for (std::string* file :
       {&bundle.files.tae_weights, &bundle.files.transformer_weights, &bundle.files.mean,
        &bundle.files.std, &bundle.files.end_latent, &bundle.text_encoder.path}) {
    if (!file->empty() && std::filesystem::path(*file).is_relative()) {
      *file = (folder / *file).lexically_normal().string();
    }
  }
  return bundle;
}

}  // namespace kinema::model
