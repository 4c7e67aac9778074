// The sampling presets: names, what applying one changes, the bytes each reads per latent at
// the published sizes, and agreement with the committed quality-guard report (a preset is
// offered exactly when the report says it passed).
#include "model/sampling/sampling_presets.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>

namespace kinema::model {
namespace {

const std::string kSource = KINEMA_SOURCE_DIR;

TEST(SamplingPresetsTest, NamesAreUniqueAndExactIsTheOfferedPublishedSampler) {
  std::set<std::string> names;
  for (const SamplingPreset& p : SamplingPresets()) {
    EXPECT_TRUE(names.insert(p.name).second) << p.name;
    EXPECT_GE(p.steps, 1) << p.name;
    EXPECT_FALSE(p.description.empty()) << p.name;
  }
  const SamplingPreset& exact = SamplingPresets().front();
  EXPECT_EQ(exact.name, "exact");
  EXPECT_TRUE(exact.offered);
  EXPECT_EQ(exact.sampler, SamplingMethod::kDdpm);
  EXPECT_EQ(exact.steps, 50);
  EXPECT_EQ(exact.precision.head, kernels::WeightPrecision::kFloat32);
  try {
    FindSamplingPreset("turbo");
    ADD_FAILURE() << "found 'turbo'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'turbo'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("exact"), std::string::npos) << e.what();
  }
}

TEST(SamplingPresetsTest, WithPresetSetsPrecisionSamplerAndClampedSteps) {
  ModelConfig config;
  config.diffusion.train_steps = 20;
  config.diffusion.sampling_steps = 20;
  const ModelConfig fast = WithPreset(config, FindSamplingPreset("dpm10-int8"));
  EXPECT_EQ(fast.diffusion.sampler, SamplingMethod::kDpmSolver);
  EXPECT_EQ(fast.diffusion.sampling_steps, 10);
  EXPECT_EQ(fast.precision.transformer, kernels::WeightPrecision::kInt8);
  EXPECT_EQ(fast.precision.head_modulation, kernels::WeightPrecision::kBFloat16);
  EXPECT_EQ(WithPreset(config, FindSamplingPreset("exact")).diffusion.sampling_steps, 20)
      << "clamped to the model's train steps";
}

TEST(SamplingPresetsTest, WeightBytesAtThePublishedSizes) {
  const ModelConfig published =
      LoadModelBundle(kSource + "/assets/configs/motionstreamer_published.yaml").config;
  const LatentWeightBytes f32 = LinearWeightBytes(published);
  // The head's per-step layers: 9 blocks x two 1792 x 1792 linears dominate (231 MB).
  const uint64_t blocks = 9ull * 2 * 1792 * 1792 * 4;
  EXPECT_GT(f32.head_step, blocks);
  EXPECT_LT(f32.head_step, blocks + 1792ull * 32 * 4 * 2 + 1);  // input and final, padded
  // Modulation: cond_embed 768 -> 1792 and 29 x 1792 adaLN outputs.
  EXPECT_EQ(f32.head_modulation, (1792ull * 768 + 29ull * 1792 * 1792) * 4);
  // Transformer: 12 layers of 4 D^2 + 3 D H (D 768, H 2048), plus wte (padded) and out_proj.
  EXPECT_EQ(f32.transformer,
            12ull * (4 * 768 * 768 + 3 * 768 * 2048) * 4 + (768ull * 16 + 768ull * 768) * 4);
  ModelConfig half = published;
  half.precision.head = kernels::WeightPrecision::kBFloat16;
  EXPECT_EQ(LinearWeightBytes(half).head_step * 2, f32.head_step);
  ModelConfig quarter = published;
  quarter.precision.head = kernels::WeightPrecision::kInt8;
  EXPECT_NEAR(static_cast<double>(LinearWeightBytes(quarter).head_step) / f32.head_step, 0.25,
              0.002);
  EXPECT_EQ(f32.Total(50, 1), f32.transformer + f32.head_modulation + 50 * f32.head_step);
}

TEST(SamplingPresetsTest, OfferedPresetsAreTheOnesTheCommittedQualityGuardPassed) {
  const std::string path = kSource + "/docs/fast_sampling/quality_guard.json";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  const nlohmann::json report = nlohmann::json::parse(in);
  std::set<std::string> reported;
  for (const nlohmann::json& entry : report.at("presets")) {
    const std::string name = entry.at("preset");
    reported.insert(name);
    EXPECT_EQ(FindSamplingPreset(name).offered, entry.at("passes").get<bool>()) << name;
  }
  for (const SamplingPreset& p : SamplingPresets()) {
    if (p.name != "exact") {
      EXPECT_TRUE(reported.count(p.name)) << p.name << " was never guarded";
    }
  }
}

}  // namespace
}  // namespace kinema::model
