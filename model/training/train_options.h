// kinema_train's options: each stage's options struct on a command line (the defaults are the
// structs', model/training/tae_training.h and ar_training.h).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "model/training/ar_training.h"
#include "model/training/tae_training.h"

namespace kinema::model {

// What every stage takes: the data set, the model config with the sizes, the work folder and
// how to run. Stages copy them into their own options (ApplyTo).
struct StageOptions {
  std::string dataset;
  std::string config;  // model config file (e.g. assets/configs/kinema_default.yaml)
  std::string work;
  int threads = 2;
  uint64_t seed = 1;
  int64_t max_clips = 0;
  int64_t stop_at = 0;
};
void AddStageOptions(CLI::App& stage, StageOptions& options);

void AddTaeOptions(CLI::App& tae, TaeTrainingOptions& options);
void AddLatentsOptions(CLI::App& latents, ExtractLatentsOptions& options);
void AddArOptions(CLI::App& ar, ArTrainingOptions& options);
void AddDecoderOptions(CLI::App& decoder, DecoderTuningOptions& options);

// The stage's options with the common ones and the model config's sizes filled in.
TaeTrainingOptions ApplyTo(const StageOptions& stage, TaeTrainingOptions options);
ExtractLatentsOptions ApplyTo(const StageOptions& stage, ExtractLatentsOptions options);
ArTrainingOptions ApplyTo(const StageOptions& stage, ArTrainingOptions options);
DecoderTuningOptions ApplyTo(const StageOptions& stage, DecoderTuningOptions options);

}  // namespace kinema::model
