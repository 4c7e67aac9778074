// Random weights for the generation benchmarks: at the small test sizes, the default model's
// or the published one's, written once to <dir>/<sizes>/ and reused. The motion never ends by
// itself (no end latent), so a benchmark's streams run as long as it says.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

#include "model/model_config.h"
#include "model/random_model.h"

namespace kinema::bench {

// `sizes`: "small", "default" or "published". Returns the model.yaml to load.
inline std::string RandomBenchModel(const std::string& sizes, const std::string& dir,
                                    const std::string& prompt) {
  using namespace kinema::model;  // NOLINT: a benchmark helper
  const std::string configs = std::string(KINEMA_SOURCE_DIR) + "/assets/configs/";
  ModelConfig config =
      sizes == "small"
          ? SmallRandomModelConfig()
          : LoadModelBundle(configs + (sizes == "default" ? "kinema_default.yaml"
                                                          : "motionstreamer_published.yaml"))
                .config;
  config.name = "random-" + sizes;
  config.sampling.end_threshold = 0;
  RandomModelOptions options;
  options.prompts = {prompt, "a person stands still"};
  options.feature_std = 0.001f;
  const std::string folder = dir + "/" + sizes;
  const std::string model_path = folder + "/model.yaml";
  if (!std::filesystem::exists(model_path)) {
    std::fprintf(stderr, "writing random %s weights to %s ...\n", sizes.c_str(), folder.c_str());
    WriteRandomModel(config, folder, options);
  }
  return model_path;
}

}  // namespace kinema::bench
