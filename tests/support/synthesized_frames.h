// A one-segment procedural clip of one motion family (model/dataset/clip.h) as the
// SmplFrames a stream would carry: for tests of what consumes motion (retargeting, the sim).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/dataset/clip.h"
#include "model/dataset/portable_random.h"
#include "model/motion/smpl_frame_conversion.h"
#include "msgs/smpl_frame.h"

namespace kinema::testing {

// `family` at 30 fps, between min_seconds and max_seconds long; stream id = family.
inline std::vector<msgs::SmplFrame> SynthesizedFrames(const std::string& family, uint64_t seed,
                                                      double min_seconds = 5.0,
                                                      double max_seconds = 6.0) {
  model::Rng rng = model::Rng::ForStream(seed, 0);
  model::ClipSamplerConfig config;
  config.families = {family};
  config.two_segment_fraction = 0.0;
  config.min_seconds = min_seconds;
  config.max_seconds = max_seconds;
  const model::SynthesizedClip clip = model::SynthesizeClip(model::SampleClipSpec(rng, config));
  std::vector<msgs::SmplFrame> frames(clip.poses.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    model::PoseToSmplFrame(clip.poses[i], clip.skeleton, &frames[i]);  // the clip's own body
    frames[i].stream = family;
    frames[i].frame = i;
  }
  return frames;
}

}  // namespace kinema::testing
