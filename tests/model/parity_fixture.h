// Shared helpers of the parity tests: the fixture set (PARITY_FIXTURES, default
// ../shared/fixtures/parity_a), its manifest, arrays by name, the model config the manifest
// describes, and comparisons that report the error they measured.
//
// Tolerances are relative to the largest magnitude of the reference array, as the fixture
// README measures the reference's own float32 noise floor: ~1e-5 for components, ~1e-4 for the
// end-to-end sampling arrays.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/model_config.h"
#include "model/motion/npy.h"
#include "model/text/text_encoder.h"
#include "model/torch/motionstreamer.h"

namespace kinema::model::parity {

inline std::string FixtureDir() {
  const char* env = std::getenv("PARITY_FIXTURES");
  return env && *env ? env : std::string(KINEMA_SHARED_DIR) + "/fixtures/parity_a";
}

inline const nlohmann::json& Manifest() {
  static const nlohmann::json manifest = [] {
    std::ifstream in(FixtureDir() + "/manifest.json");
    if (!in) throw std::runtime_error("cannot open " + FixtureDir() + "/manifest.json");
    return nlohmann::json::parse(in);
  }();
  return manifest;
}

// The array the manifest calls `name` (e.g. "tae_enc64_mu").
inline NpyArray Array(const std::string& name) {
  const auto& files = Manifest().at("files");
  if (!files.contains(name)) throw std::runtime_error("the manifest has no array '" + name + "'");
  return ReadNpy(FixtureDir() + "/" + files.at(name).at("file").get<std::string>());
}
inline std::vector<float> Floats(const std::string& name) { return Array(name).ToFloats(); }
inline std::vector<double> Doubles(const std::string& name) { return Array(name).ToDoubles(); }
inline std::vector<int64_t> Ints(const std::string& name) {
  const std::vector<double> d = Array(name).ToDoubles();
  return std::vector<int64_t>(d.begin(), d.end());
}
inline bool HasArray(const std::string& name) { return Manifest().at("files").contains(name); }

// The architecture the manifest records, as a ModelConfig.
inline ModelConfig ConfigFromManifest() {
  const auto& c = Manifest().at("config");
  const auto& tae = c.at("tae");
  const auto& ar = c.at("ar");
  ModelConfig config;
  config.name = "parity fixtures " + Manifest().value("fixture_set", std::string("?"));
  config.tae.frame_dim = tae.at("input_emb_width").get<int>();
  config.tae.width = tae.at("hidden_size").get<int>();
  config.tae.down_t = tae.at("down_t").get<int>();
  config.tae.stride_t = tae.at("stride_t").get<int>();
  config.tae.depth = tae.at("depth").get<int>();
  config.tae.dilation_growth_rate = tae.at("dilation_growth_rate").get<int>();
  config.tae.latent_dim = tae.at("latent_dim").get<int>();
  config.tae.logvar_min = tae.at("clip_range").at(0).get<float>();
  config.tae.logvar_max = tae.at("clip_range").at(1).get<float>();
  config.transformer.block_size = ar.at("block_size").get<int>();
  config.transformer.layers = ar.at("n_layer").get<int>();
  config.transformer.heads = ar.at("n_head").get<int>();
  config.transformer.embed_dim = ar.at("n_embd").get<int>();
  config.transformer.text_dim = ar.at("T5_xxl_dim").get<int>();
  config.transformer.mlp_hidden = ar.value("mlp_hidden", 0);
  config.head.width = ar.at("width").get<int>();
  config.head.blocks = ar.at("num_diffusion_head_layers").get<int>();
  config.diffusion.train_steps = ar.at("diffusion_steps").get<int>();
  const auto& steps = ar.at("num_sampling_steps");  // the reference passes it as a string
  config.diffusion.sampling_steps =
      steps.is_string() ? std::stoi(steps.get<std::string>()) : steps.get<int>();
  config.diffusion.schedule = ar.at("noise_schedule").get<std::string>();
  config.Validate();
  return config;
}

// The fixture files the model loads: checkpoints, statistics and the reference end latent.
inline ModelFiles FixtureFiles() {
  const auto file = [](const std::string& name) {
    return FixtureDir() + "/" + Manifest().at("files").at(name).at("file").get<std::string>();
  };
  ModelFiles files;
  files.tae_weights = FixtureDir() + "/tae.pth";
  files.transformer_weights = FixtureDir() + "/trans.pth";
  files.mean = file("tae_mean_f64");
  files.std = file("tae_std_f64");
  files.end_latent = file("reference_end_latent");
  return files;
}

// What the reference's fake tokenizer returns: every run's prompt -> ar_text_feat, '' ->
// ar_empty_feat.
inline std::shared_ptr<const EmbeddingTable> FixtureTextTable() {
  const std::vector<float> text = Floats("ar_text_feat");
  std::map<std::string, std::vector<float>> table = {{"", Floats("ar_empty_feat")}};
  for (const auto& [name, run] : Manifest().at("runs").items()) {
    table.emplace(run.at("tokenizer_calls").at(0).get<std::string>(), text);
  }
  return std::make_shared<EmbeddingTable>(std::move(table), static_cast<int>(text.size()),
                                          "parity fixtures");
}

// The reference model of the fixture set, loaded once per test program.
inline const MotionStreamer& FixtureModel() {
  static const std::unique_ptr<MotionStreamer> model =
      MotionStreamer::Load(ConfigFromManifest(), FixtureFiles(), FixtureTextTable());
  return *model;
}

// A fixture array as a FloatArray, with its leading batch dimension of 1 dropped if `unbatch`.
inline FloatArray Tensor(const std::string& name, bool unbatch = false) {
  const NpyArray a = Array(name);
  std::vector<int64_t> shape = a.shape;
  if (unbatch) {
    if (shape.empty() || shape[0] != 1) throw std::runtime_error(name + " has no batch of 1");
    shape.erase(shape.begin());
  }
  return FloatArray(shape, a.ToFloats());
}

struct Error {
  double max_abs = 0.0;  // max |ours - ref|
  double max_ref = 0.0;  // max |ref|
  double relative() const { return max_abs / std::max(max_ref, 1e-30); }
};

template <typename A, typename B>
Error Compare(const std::vector<A>& ours, const std::vector<B>& ref) {
  Error e;
  for (size_t i = 0; i < ref.size() && i < ours.size(); ++i) {
    const double r = static_cast<double>(ref[i]);
    const double o = static_cast<double>(ours[i]);
    e.max_ref = std::max(e.max_ref, std::abs(r));
    e.max_abs = std::isfinite(o) ? std::max(e.max_abs, std::abs(o - r)) : INFINITY;
  }
  return e;
}

// Expects max|ours - ref| <= tolerance * max|ref| and prints the measured error.
template <typename A, typename B>
Error ExpectClose(const std::string& what, const std::vector<A>& ours, const std::vector<B>& ref,
                  double tolerance) {
  EXPECT_EQ(ours.size(), ref.size()) << what;
  const Error e = Compare(ours, ref);
  std::printf("[parity] %-40s max|diff| %.3e  max|ref| %.3e  relative %.3e  (tolerance %.0e)\n",
              what.c_str(), e.max_abs, e.max_ref, e.relative(), tolerance);
  EXPECT_LE(e.max_abs, tolerance * std::max(e.max_ref, 1e-30)) << what;
  return e;
}

// The middle parts of the manifest's array names that start with `prefix` and end with
// `suffix`, sorted. E.g. ("tae_", "_in") -> {"dec16", "dec5r", "dec7", "enc30", ...}.
inline std::vector<std::string> ArrayGroups(const std::string& prefix, const std::string& suffix) {
  std::vector<std::string> groups;
  for (const auto& [name, entry] : Manifest().at("files").items()) {
    if (name.size() > prefix.size() + suffix.size() &&
        name.compare(0, prefix.size(), prefix) == 0 &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      groups.push_back(name.substr(prefix.size(), name.size() - prefix.size() - suffix.size()));
    }
  }
  std::sort(groups.begin(), groups.end());
  return groups;
}

// Rows [begin, end) of a row-major array with rows of `width` values.
template <typename T>
std::vector<T> Rows(const std::vector<T>& values, size_t width, size_t begin, size_t end) {
  return std::vector<T>(values.begin() + begin * width, values.begin() + end * width);
}

constexpr double kComponentTolerance = 1e-5;  // the fixture README: ~1e-5 for components
constexpr double kSamplingTolerance = 1e-4;   // ~1e-4 for end-to-end sampling arrays

}  // namespace kinema::model::parity
