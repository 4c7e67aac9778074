#include "model/model_config.h"

#include <gtest/gtest.h>

#include <string>

namespace kinema::model {
namespace {

const std::string kPublished =
    std::string(KINEMA_SOURCE_DIR) + "/assets/configs/motionstreamer_published.yaml";

constexpr char kMinimal[] = R"(
format: kinema-model-config
version: 1
tae: {frame_dim: 272, width: 64, down_t: 2, stride_t: 2, depth: 3, dilation_growth_rate: 3, latent_dim: 16}
transformer: {block_size: 78, layers: 2, heads: 4, embed_dim: 64, text_dim: 768}
head: {width: 96, blocks: 3}
diffusion: {train_steps: 50}
)";

void ExpectConfigError(const std::string& yaml, const std::string& needle) {
  try {
    ParseModelBundle(yaml, "test.yaml");
    ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const msgs::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.yaml"), std::string::npos) << e.what();
  }
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ModelConfigTest, PublishedConfigHasThePublishedSizes) {
  const ModelBundle bundle = LoadModelBundle(kPublished);
  const ModelConfig& c = bundle.config;
  EXPECT_EQ(c.tae.width, 1024);
  EXPECT_EQ(c.tae.frames_per_latent(), 4);
  EXPECT_EQ(c.tae.logvar_min, -30.0f);
  EXPECT_EQ(c.tae.logvar_max, 20.0f);
  EXPECT_EQ(c.transformer.layers, 12);
  EXPECT_EQ(c.transformer.heads, 12);
  EXPECT_EQ(c.transformer.embed_dim, 768);
  EXPECT_EQ(c.transformer.ResolvedMlpHidden(), 2048);
  EXPECT_EQ(c.head.width, 1792);
  EXPECT_EQ(c.head.blocks, 9);
  EXPECT_EQ(c.diffusion.sampling_steps, 50);
  EXPECT_EQ(c.sampling.cfg_scale, 4.0f);
  EXPECT_EQ(c.sampling.end_threshold, 0.1f);
  // Relative paths are resolved against the config's folder.
  EXPECT_EQ(bundle.files.tae_weights,
            std::string(KINEMA_SOURCE_DIR) + "/assets/configs/Causal_TAE/net_last.pth");
  EXPECT_EQ(bundle.text_encoder.kind, "table");
}

TEST(ModelConfigTest, OptionalValuesGetTheirDefaults) {
  const ModelConfig c = ParseModelBundle(kMinimal, "test.yaml").config;
  EXPECT_EQ(c.transformer.ResolvedMlpHidden(), 256);  // the rule of the published code at D=64
  EXPECT_EQ(c.diffusion.sampling_steps, 50);
  EXPECT_EQ(c.transformer.rope_base, 10000.0);
  EXPECT_EQ(c.head.frequency_dim, 256);
  EXPECT_EQ(c.diffusion.clip_x0, 0.0f);  // the published sampler: no clipping
  const ModelConfig clipped =
      ParseModelBundle(Replace(kMinimal, "train_steps: 50", "train_steps: 50, clip_x0: 4.5"),
                       "test.yaml")
          .config;
  EXPECT_EQ(clipped.diffusion.clip_x0, 4.5f);
  // The whole block is the window, and an append keeps all of it, unless the config says less.
  EXPECT_EQ(c.transformer.ResolvedWindowLatents(), 77);
  EXPECT_EQ(c.transformer.append_context_latents, 0);
  const ModelConfig windowed = ParseModelBundle(Replace(kMinimal, "text_dim: 768",
                                                        "text_dim: 768, window_latents: 40, "
                                                        "append_context_latents: 20"),
                                                "test.yaml")
                                   .config;
  EXPECT_EQ(windowed.transformer.ResolvedWindowLatents(), 40);
  EXPECT_EQ(windowed.transformer.append_context_latents, 20);
  // Guidance after an appended prompt is the published one unless the config says otherwise.
  EXPECT_EQ(c.sampling.append_contrast_latents, 0);
  const ModelConfig contrasted =
      ParseModelBundle(std::string(kMinimal) + "sampling: {append_contrast_latents: 4}\n",
                       "test.yaml")
          .config;
  EXPECT_EQ(contrasted.sampling.append_contrast_latents, 4);
  // So does the end after an appended prompt.
  EXPECT_EQ(c.sampling.append_min_latents, 0);
  const ModelConfig guarded =
      ParseModelBundle(std::string(kMinimal) + "sampling: {append_min_latents: 8}\n", "test.yaml")
          .config;
  EXPECT_EQ(guarded.sampling.append_min_latents, 8);
}

TEST(ModelConfigTest, BadConfigsAreClearErrors) {
  const std::string ok = kMinimal;
  ExpectConfigError("[1, 2]", "mapping");
  ExpectConfigError("format: [", "not valid YAML");
  ExpectConfigError(Replace(ok, "format: kinema-model-config", "format: other"), "'format'");
  ExpectConfigError(Replace(ok, "version: 1", "version: 7"), "version 7 is not supported");
  ExpectConfigError(Replace(ok, "width: 64,", "widht: 64,"), "unknown key tae.widht");
  ExpectConfigError(Replace(ok, "width: 64,", ""), "tae.width is required");
  ExpectConfigError(Replace(ok, "width: 64,", "width: many,"),
                    "tae.width (line 4): expected an integer, found \"many\"");
  ExpectConfigError(Replace(ok, "heads: 4", "heads: 5"), "multiple of transformer.heads");
  ExpectConfigError(Replace(ok, "heads: 4", "heads: 64"), "must be even");
  ExpectConfigError(Replace(ok, "stride_t: 2", "stride_t: 3"), "tae.stride_t must be 2");
  ExpectConfigError(Replace(ok, "train_steps: 50", "train_steps: 50, sampling_steps: 60"),
                    "sampling_steps");
  ExpectConfigError(Replace(ok, "train_steps: 50", "train_steps: 50, schedule: linear"),
                    "'linear' is not supported");
  ExpectConfigError(Replace(ok, "train_steps: 50", "train_steps: 50, clip_x0: -1"),
                    "diffusion.clip_x0 must be >= 0");
  ExpectConfigError(Replace(ok, "text_dim: 768", "text_dim: 768, window_latents: 78"),
                    "transformer.window_latents must be in [0, block_size - 1 = 77]");
  ExpectConfigError(
      Replace(ok, "text_dim: 768", "text_dim: 768, window_latents: 10, append_context_latents: 11"),
      "transformer.append_context_latents must be in [0, the window = 10]");
  ExpectConfigError(ok + "sampling: {append_contrast_latents: -1}\n",
                    "sampling.append_contrast_latents must be >= 0");
  ExpectConfigError(ok + "sampling: {append_min_latents: -2}\n",
                    "sampling.append_min_latents must be >= 0");
  ExpectConfigError(ok + "extras: 1\n", "unknown key extras");
  ExpectConfigError(Replace(ok, "head: {width: 96, blocks: 3}", ""), "head.width is required");
}

}  // namespace
}  // namespace kinema::model
