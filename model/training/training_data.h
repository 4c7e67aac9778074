// Reading a training data set (the HumanML3D-272 layout model/dataset/dataset_writer.h writes) and
// the latents extracted from it, for the trainers (model/training/tae_training.h, ar_training.h).
// Plain C++, no LibTorch.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "model/float_array.h"
#include "model/motion/features.h"

namespace kinema::model {

// One caption of a clip and the part of the clip it describes.
struct ClipCaption {
  std::string text;
  double from_seconds = 0.0;  // 0 and 0: the whole clip
  double to_seconds = 0.0;
};

struct TrainingClip {
  std::string id;                     // "000042"
  FloatArray frames;                  // [T, frame_dim], normalised if asked; empty if not read
  std::vector<ClipCaption> captions;  // texts/<id>.txt, in file order
};

struct TrainingSet {
  std::vector<TrainingClip> clips;
  std::vector<float> mean, std;  // [frame_dim] from mean.npy / std.npy
};

// The clip ids of `split` ("train", "val" or "test") from DIR/<split>.txt, in file order. Throws
// std::runtime_error naming the file if the folder or the file is missing, or a line is not a
// clip id (digits only) or its motion file does not exist.
std::vector<std::string> ReadSplit(const std::string& dataset, const std::string& split);

// Captions of clip `id` from DIR/texts/<id>.txt ("caption#tokens#from#to" lines). Throws
// std::runtime_error naming the file for a missing file or a malformed line.
std::vector<ClipCaption> ReadCaptions(const std::string& dataset, const std::string& id);

struct TrainingSetOptions {
  std::string split = "train";
  bool read_motions = true;  // read motions/<id>.npy into TrainingClip::frames
  bool normalize = true;     // (x - mean) / std
  int64_t max_clips = 0;     // the first max_clips ids of the split; 0: all
};

// Reads the split, its captions, the statistics and (optionally) the motions. Throws
// std::runtime_error naming the file that is missing or malformed (a motion that is not
// [T, frame_dim] float32 included).
TrainingSet ReadTrainingSet(const std::string& dataset, const TrainingSetOptions& options,
                            int frame_dim = 272);

// A real clip (.npy [T, frame_dim] de-normalised features, e.g. ../shared/data's) at the
// model's 30 fps: decoded, resampled (rotations slerped) and encoded again when it was recorded
// at another rate `fps` (the features hold per-frame velocities). Throws std::runtime_error
// naming the file if it cannot be read or is not [T, 272].
FloatArray ReadClipAt30Fps(const std::string& path, double fps);

// Features [T, D] as float32 (the trainers' arrays).
FloatArray FeaturesToArray(const FeatureMatrix& features);

// Where one AR training sequence lies on a caption's span [begin, end) of a clip's latents: the
// latents [start, start + count), of which those from `first_target` on are trained (their
// targets; the end latent follows the span's last). Usually a random window of at most
// `max_latents` inside the span; for a span longer than that, with probability `end_share` the
// window that ends at the span's end, so that the end latent is trained on long motions too (a
// uniform window reaches it once in length - max_latents + 1). For a span after other motion
// (begin > 0), with probability `context_share` the window instead starts
// 1 .. min(begin, max_latents / 2) latents before it: that motion is context only, as in a
// stream where this caption was appended.
struct TrainingWindow {
  int64_t start = 0, count = 0, first_target = 0;
};
TrainingWindow ChooseTrainingWindow(int64_t begin, int64_t end, int64_t max_latents,
                                    double context_share, double end_share, std::mt19937_64& rng);

}  // namespace kinema::model
