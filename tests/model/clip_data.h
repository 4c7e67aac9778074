// Shared test helpers: the real clip in ../shared/data/ and error measures between poses.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "model/motion/features.h"
#include "model/motion/npy.h"
#include "model/motion/rotation.h"
#include "model/motion/smpl_body.h"

namespace kinema::model::testing {

inline std::string DataPath(const std::string& name) {
  return std::string(KINEMA_SHARED_DIR) + "/data/" + name;
}

// clip_000000_272.npy (or another 272 file in data/): [1287, 272] at 60 fps, not normalised.
inline FeatureMatrix LoadClip(const std::string& name = "clip_000000_272.npy") {
  return ReadFeatures(DataPath(name));
}

// Every `step`-th element, starting with the first.
template <typename T>
std::vector<T> EveryNth(const std::vector<T>& items, size_t step) {
  std::vector<T> out;
  for (size_t i = 0; i < items.size(); i += step) out.push_back(items[i]);
  return out;
}

// Heading of frame 0 of clip_000000_smpl85.npy. Despite data/README.md, that file is the SMPL
// fit *before* the 272 pipeline's face-z step: its root rotations are turned by this angle about
// Y relative to clip_000000_joints.npy and the 272 clip (which face +Z at frame 0).
inline constexpr double kSmpl85Frame0Heading = 0.17044;  // rad

// The body-model oracle at 60 fps, in the frame of clip_000000_joints.npy and the 272 clip:
// rotations from clip_000000_smpl85.npy (axis-angle root + 21 joints) with the root turned to
// face +Z at frame 0 (the face-z step), positions = the first 22 joints of
// clip_000000_joints.npy; root_position = joint 0.
inline std::vector<SmplPose> BodyModelPoses() {
  const std::vector<double> smpl = ReadNpy(DataPath("clip_000000_smpl85.npy")).ToDoubles();
  const NpyArray joints_array = ReadNpy(DataPath("clip_000000_joints.npy"));
  const std::vector<double> joints = joints_array.ToDoubles();
  const size_t frames = static_cast<size_t>(joints_array.shape[0]);
  const size_t per_frame = static_cast<size_t>(joints_array.shape[1] * 3);
  std::vector<SmplPose> poses(frames);
  for (size_t i = 0; i < frames; ++i) {
    for (int j = 0; j < kJointCount; ++j) {
      const double* aa = smpl.data() + i * 85 + 3 * j;
      poses[i].local_rotations[j] = MatrixFromAxisAngle(Eigen::Vector3d(aa[0], aa[1], aa[2]));
      const double* p = joints.data() + i * per_frame + 3 * j;
      poses[i].positions[j] = Eigen::Vector3d(p[0], p[1], p[2]);
    }
    poses[i].root_position = poses[i].positions[0];
  }
  const Eigen::Matrix3d face_z = RotationY(HeadingAngle(poses[0].local_rotations[0]));
  for (SmplPose& pose : poses) {
    pose.local_rotations[0] = face_z * pose.local_rotations[0];
    SyncQuaternions(&pose);
  }
  return poses;
}

// Largest and mean distance between corresponding joint positions, m.
struct PositionError {
  double max = 0.0;
  double mean = 0.0;
};
inline PositionError Compare(const std::vector<JointPositions>& a,
                             const std::vector<JointPositions>& b) {
  PositionError e;
  size_t n = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    for (int j = 0; j < kJointCount; ++j) {
      const double d = (a[i][j] - b[i][j]).norm();
      e.max = std::max(e.max, d);
      e.mean += d;
      ++n;
    }
  }
  if (n > 0) e.mean /= static_cast<double>(n);
  return e;
}

inline std::vector<JointPositions> RouteA(const std::vector<SmplPose>& poses) {
  std::vector<JointPositions> out;
  for (const SmplPose& p : poses) out.push_back(p.positions);
  return out;
}
inline std::vector<JointPositions> RouteB(const std::vector<SmplPose>& poses) {
  std::vector<JointPositions> out;
  for (const SmplPose& p : poses) out.push_back(p.fk_positions);
  return out;
}

// Largest geodesic angle between corresponding local rotations, rad.
inline double MaxRotationError(const std::vector<SmplPose>& a, const std::vector<SmplPose>& b) {
  double worst = 0.0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    for (int j = 0; j < kJointCount; ++j) {
      worst =
          std::max(worst, RotationAngleBetween(a[i].local_rotations[j], b[i].local_rotations[j]));
    }
  }
  return worst;
}

}  // namespace kinema::model::testing
