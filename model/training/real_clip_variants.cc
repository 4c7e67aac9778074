#include "model/training/real_clip_variants.h"

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <stdexcept>

#include "model/motion/features.h"
#include "model/motion/motion_codec.h"
#include "model/motion/smpl_body.h"
#include "model/training/training_data.h"

namespace kinema::model {
namespace {

// The body of `poses` with every bone scaled and every body joint (not the root, which carries
// the heading and the path) turned by one fixed random rotation: the same motion by a slightly
// different person. Positions follow by forward kinematics from the pelvis, which keeps its path.
std::vector<SmplPose> PosedCopy(const std::vector<SmplPose>& poses,
                                const RealClipAugmentation& augmentation, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Skeleton skeleton = MeasureSkeleton(poses.front());
  for (int j = 1; j < kJointCount; ++j) {
    skeleton.offsets[j] *= 1.0 + augmentation.bone_jitter * unit(rng);
  }
  std::array<Eigen::Matrix3d, kJointCount> turn;
  turn[0].setIdentity();
  for (int j = 1; j < kJointCount; ++j) {
    Eigen::Vector3d axis(unit(rng), unit(rng), unit(rng));
    if (axis.norm() < 1e-6) axis = Eigen::Vector3d::UnitX();
    const double angle = augmentation.joint_jitter_deg * M_PI / 180.0 * std::abs(unit(rng));
    turn[j] = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  }
  std::vector<SmplPose> copy = poses;
  for (SmplPose& pose : copy) {
    for (int j = 1; j < kJointCount; ++j)
      pose.local_rotations[j] = pose.local_rotations[j] * turn[j];
    ForwardKinematics(skeleton, pose.root_position, pose.local_rotations, &pose.positions);
    SyncQuaternions(&pose);
  }
  return copy;
}

}  // namespace

std::vector<FloatArray> RealClipVariants(const std::string& path, double fps, double train_fraction,
                                         const RealClipAugmentation& augmentation) {
  const auto require = [&](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument(path + ": real clip augmentation: " + what);
  };
  require(!augmentation.speeds.empty(), "no playback speed");
  for (double speed : augmentation.speeds) {
    require(std::isfinite(speed) && speed >= 0.25 && speed <= 4.0,
            "playback speeds must lie in [0.25, 4]");
  }
  require(augmentation.posed_copies >= 0, "posed copies must be >= 0");
  require(std::isfinite(augmentation.joint_jitter_deg) && augmentation.joint_jitter_deg >= 0 &&
              augmentation.joint_jitter_deg <= 45,
          "joint jitter must lie in [0, 45] degrees");
  require(std::isfinite(augmentation.bone_jitter) && augmentation.bone_jitter >= 0 &&
              augmentation.bone_jitter <= 0.3,
          "bone jitter must lie in [0, 0.3]");
  std::mt19937_64 rng(augmentation.seed);
  std::vector<FloatArray> variants;
  for (double speed : augmentation.speeds) {
    // Played `speed` times as fast: the recording read as if made at speed * fps.
    const FloatArray clip = ReadClipAt30Fps(path, fps * speed);
    int64_t frames = static_cast<int64_t>(std::floor(clip.dim(0) * train_fraction));
    // A resampled variant's last frame may blend in the recording's first held-out one.
    if (speed != 1.0 && train_fraction < 1.0) frames = std::max<int64_t>(0, frames - 1);
    const int64_t dim = clip.dim(1);
    FloatArray part({frames, dim},
                    std::vector<float>(clip.values.begin(), clip.values.begin() + frames * dim));
    if (augmentation.posed_copies > 0 && frames > 0) {
      FeatureMatrix features(frames, dim);
      for (int64_t i = 0; i < frames * dim; ++i) features.data()[i] = part.values[i];
      const std::vector<SmplPose> poses = DecodeSequence(features);
      variants.push_back(std::move(part));
      for (int c = 0; c < augmentation.posed_copies; ++c) {
        variants.push_back(FeaturesToArray(EncodeSequence(PosedCopy(poses, augmentation, rng))));
      }
    } else {
      variants.push_back(std::move(part));
    }
  }
  return variants;
}

}  // namespace kinema::model
