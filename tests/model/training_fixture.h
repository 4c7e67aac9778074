// Shared by the training tests: a small generated data set and tiny model sizes, so that a few
// dozen real training steps take about a second.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "model/dataset/dataset_writer.h"
#include "model/model_config.h"

namespace kinema::model::testing {

// A fresh folder under /tmp, removed by the caller (or left for inspection on failure).
inline std::string TempFolder(const std::string& name) {
  const std::string path = "/tmp/kinema-train-test-" + std::to_string(::getpid()) + "-" + name;
  std::filesystem::remove_all(path);
  std::filesystem::create_directories(path);
  return path;
}

// `count` clips of 2-4 s from a few families (walks, jumps, waves): every clip has >= 64 frames.
inline std::string MakeSmallDataset(const std::string& dir, int count = 40) {
  DatasetConfig config;
  config.count = count;
  config.seed = 3;
  config.threads = 2;
  config.clips.min_seconds = 2.2;
  config.clips.max_seconds = 4.0;
  config.clips.families = {"walk_forward", "jump_in_place", "wave", "squat"};
  config.val_fraction = 0.1;
  config.test_fraction = 0.1;
  WriteDataset(dir, config);
  return dir;
}

// A model of tiny sizes (the text feature keeps the encoder's 768).
inline ModelConfig TinyConfig() {
  ModelConfig c;
  c.name = "tiny test model";
  c.tae.width = 32;
  c.tae.depth = 1;
  c.tae.latent_dim = 8;
  c.transformer.block_size = 24;
  c.transformer.layers = 1;
  c.transformer.heads = 2;
  c.transformer.embed_dim = 32;
  c.transformer.text_dim = 768;
  c.head.width = 32;
  c.head.blocks = 2;
  c.diffusion.train_steps = 50;
  c.diffusion.sampling_steps = 10;
  c.sampling.max_latents = 6;
  return c;
}

}  // namespace kinema::model::testing
