// Real clips for the TAE or decoder training, multiplied: the procedural data set lacks real
// poses, and one real clip learnt alone is reproduced while its other poses are not.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/float_array.h"

namespace kinema::model {

// Variants of a real clip's training part for the TAE or decoder training: the motion played at
// other speeds, and copies of it on a slightly different body and with a slightly different
// posture. A real clip is a few hundred frames of one person: learnt alone, those poses are
// reproduced and the clip's other poses are not.
struct RealClipAugmentation {
  std::vector<double> speeds{1.0};  // playback speeds (1: as recorded; 0.8: slower)
  int posed_copies = 0;             // copies per speed with jittered joints and bones
  double joint_jitter_deg = 8.0;    // each body joint turned by a fixed random rotation <= this
  double bone_jitter = 0.05;        // each bone's length scaled by a factor in [1 -+ this]
  uint64_t seed = 1;
};

// The first `train_fraction` of the real clip at `path` (recorded at `fps`) at 30 fps, once per
// speed of `augmentation`, each followed by its posed copies: de-normalised features, [T, 272]
// each. The held-out rest of the clip enters no variant: a slower or faster variant ends a frame
// before the same instant of the motion. Throws std::runtime_error as ReadClipAt30Fps, and
// std::invalid_argument for a speed or jitter outside its range.
std::vector<FloatArray> RealClipVariants(const std::string& path, double fps, double train_fraction,
                                         const RealClipAugmentation& augmentation);

}  // namespace kinema::model
