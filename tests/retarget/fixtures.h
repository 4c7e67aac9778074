// Shared fixtures of the retarget tests: the three robots with their mapping configs, and the
// real clip as SmplFrames (decoded with the codec by model/motion_input, resampled to 30 fps).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "model/motion/motion_input.h"
#include "retarget/ik/retarget.h"

namespace kinema::retarget::testing {

inline std::string SourcePath(const std::string& relative) {
  return std::string(KINEMA_SOURCE_DIR) + "/" + relative;
}
inline std::string SharedPath(const std::string& relative) {
  return std::string(KINEMA_SHARED_DIR) + "/" + relative;
}

inline const std::string kKinemaConfig = "assets/robots/kinema_humanoid/retarget.yaml";
inline const std::string kG1Config = "assets/robots/unitree_g1/retarget.yaml";
inline const std::string kTposeConfig = "tests/testdata/tpose_bot.retarget.yaml";
inline const std::string kG1Mjcf = "robots/unitree_g1/g1_mj222.xml";

// The robots by name: "kinema", "g1" (config from assets/, model from ../shared/) and "tpose"
// (the untuned test robot in tests/testdata/).
inline RetargetModel LoadRobot(const std::string& name,
                               const std::vector<std::string>& overrides = {}) {
  if (name == "g1") {
    return RetargetModel::Load(SourcePath(kG1Config), overrides, SharedPath(kG1Mjcf));
  }
  return RetargetModel::Load(SourcePath(name == "tpose" ? kTposeConfig : kKinemaConfig), overrides);
}

// clip_000000_272.npy (or the mirrored clip_M000000_272.npy) at 30 fps: 644 frames. Decoded
// once per process.
inline const std::vector<msgs::SmplFrame>& ClipFrames(bool mirrored = false) {
  static std::map<bool, std::vector<msgs::SmplFrame>> cache;
  auto it = cache.find(mirrored);
  if (it == cache.end()) {
    const std::string file = mirrored ? "data/clip_M000000_272.npy" : "data/clip_000000_272.npy";
    it = cache.emplace(mirrored, model::LoadMotion(SharedPath(file)).frames).first;
  }
  return it->second;
}

}  // namespace kinema::retarget::testing
