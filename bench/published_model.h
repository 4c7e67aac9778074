// What the benchmarks at the published sizes share: random weights of the published shapes
// (written once to a folder, by a child process, so that the measuring process's peak RSS is
// that of loading and running the model only), their file names, and small helpers (medians,
// timing, RSS).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/median.h"
#include "model/checkpoint/safetensors.h"
#include "model/checkpoint/torch_zip.h"
#include "model/model_config.h"
#include "model/motion/npy.h"
#include "model/random_model.h"
#include "model/sampling/noise.h"
#include "model/text/text_encoder.h"
#include "model/torch/motionstreamer.h"
#include "msgs/clock.h"

namespace kinema::bench {

using model::EmbeddingTable;
using model::ModelConfig;
using model::ModelFiles;
using model::MotionStreamer;
using model::RandomWeights;
using model::SeededNoise;
using model::StateDict;
using model::WriteNpy;
using model::WriteSafetensors;
using model::WriteTorchCheckpoint;

constexpr char kPrompt[] = "a person walks forward";

using msgs::SecondsSince;

// VmHWM / VmRSS of this process, in MiB.
inline double ProcStatusMiB(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1)) / 1024.0;
  }
  return NAN;
}

inline std::vector<float> Normal(size_t n, uint64_t seed, float scale) {
  std::vector<float> v(n);
  SeededNoise(seed).Normal(v.data(), static_cast<int>(n));
  for (float& x : v) x *= scale;
  return v;
}

struct BenchFiles {
  ModelFiles torch_files;  // tae.pth + trans.pth, as published
  ModelFiles safetensors_files;
  std::string table;
};

inline BenchFiles Files(const std::string& dir) {
  BenchFiles f;
  f.torch_files = {dir + "/tae.pth", dir + "/trans.pth", dir + "/mean.npy", dir + "/std.npy",
                   dir + "/end_latent.npy"};
  f.safetensors_files = f.torch_files;
  f.safetensors_files.tae_weights = f.safetensors_files.transformer_weights =
      dir + "/model.safetensors";
  f.table = dir + "/table.json";
  return f;
}

// Writes the random weights unless `dir` has them; in a child process (see the file comment).
inline void EnsureWeights(const std::string& dir, const ModelConfig& config) {
  const std::string done = dir + "/complete";
  if (std::filesystem::exists(done)) return;
  std::fprintf(stderr, "writing random published-size weights to %s (once) ...\n", dir.c_str());
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("fork failed");
  if (child == 0) {
    try {
      std::filesystem::create_directories(dir);
      const BenchFiles f = Files(dir);
      StateDict tae = RandomWeights(MotionStreamer::ExpectedTaeWeights(config), config, 1000);
      StateDict trans =
          RandomWeights(MotionStreamer::ExpectedTransformerWeights(config), config, 2000);
      WriteTorchCheckpoint(f.torch_files.tae_weights, {{"net", tae}});
      WriteTorchCheckpoint(f.torch_files.transformer_weights, {{"trans", trans}});
      StateDict all = std::move(tae);
      all.insert(trans.begin(), trans.end());
      WriteSafetensors(f.safetensors_files.tae_weights, all, {{"format", "kinema"}});
      const int frame_dim = config.tae.frame_dim;
      WriteNpy(f.torch_files.mean, {frame_dim}, std::vector<float>(frame_dim, 0.0f));
      WriteNpy(f.torch_files.std, {frame_dim}, std::vector<float>(frame_dim, 1.0f));
      WriteNpy(f.torch_files.end_latent, {1, config.tae.latent_dim},
               Normal(config.tae.latent_dim, 7, 1.0f));
      const size_t text = config.transformer.text_dim;
      EmbeddingTable({{kPrompt, Normal(text, 8, 0.036f)}, {"", Normal(text, 9, 0.036f)}},
                     static_cast<int>(text), "random")
          .Save(f.table);
      std::ofstream(done) << "ok\n";
      std::_Exit(0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "writing the weights failed: %s\n", e.what());
      std::_Exit(1);
    }
  }
  int status = 0;
  waitpid(child, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error("writing the random weights failed");
  }
}

}  // namespace kinema::bench
