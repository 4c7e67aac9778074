// The sentence-T5 fixture set the tests read (ST5_FIXTURES, default ../shared/fixtures/
// sentence_t5): its manifest, arrays by name, prompts and the encoder loaded from its model/
// folder. Every size comes from the files.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/motion/npy.h"
#include "model/text/sentence_t5.h"

namespace kinema::model::st5 {

inline std::string FixtureDir() {
  const char* env = std::getenv("ST5_FIXTURES");
  return env && *env ? env : std::string(KINEMA_SHARED_DIR) + "/fixtures/sentence_t5";
}

inline std::string ModelDir() { return FixtureDir() + "/model"; }

inline nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  return nlohmann::json::parse(in);
}

inline const nlohmann::json& Manifest() {
  static const nlohmann::json manifest = ReadJsonFile(FixtureDir() + "/manifest.json");
  return manifest;
}

inline const nlohmann::json& Prompts() {
  static const nlohmann::json prompts = ReadJsonFile(FixtureDir() + "/prompts.json");
  return prompts;
}

inline bool HasArray(const std::string& name) { return Manifest().at("files").contains(name); }

inline NpyArray Array(const std::string& name) {
  if (!HasArray(name)) throw std::runtime_error("the manifest has no array '" + name + "'");
  return ReadNpy(FixtureDir() + "/" +
                 Manifest().at("files").at(name).at("file").get<std::string>());
}

inline std::vector<int> Ints(const std::string& name) {
  const std::vector<double> values = Array(name).ToDoubles();
  return std::vector<int>(values.begin(), values.end());
}

// The encoder of the fixture folder, loaded once (2 threads, as on the target machine).
inline const SentenceT5Encoder& Encoder() {
  static const std::shared_ptr<const SentenceT5Encoder> encoder =
      SentenceT5Encoder::Load(ModelDir(), 2);
  return *encoder;
}

// The README's bounds on max |ours - reference| (float32 and float64 references alike).
struct Tolerance {
  double last_hidden_state = 2e-4;
  double mean_pooled = 2e-5;
  double dense = 5e-5;
  double embedding = 5e-6;
};

// max |a - b| over the positions where `keep` (one flag per row of `width` values) is set; all
// positions when it is empty.
inline double MaxAbsDiff(const std::vector<float>& ours, const std::vector<double>& reference,
                         int width = 1, const std::vector<int>& keep = {}) {
  EXPECT_EQ(ours.size(), reference.size());
  double worst = 0.0;
  for (size_t i = 0; i < std::min(ours.size(), reference.size()); ++i) {
    if (!keep.empty() && !keep[i / width]) continue;
    const double diff = std::abs(static_cast<double>(ours[i]) - reference[i]);
    if (!(diff <= worst)) worst = diff;  // NaN propagates as the worst
  }
  return worst;
}

}  // namespace kinema::model::st5
