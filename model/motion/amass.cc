#include "model/motion/amass.h"

#include <cmath>

#include "model/motion/resample.h"
#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::string text;
  for (int64_t d : shape) text += (text.empty() ? "" : ", ") + std::to_string(d);
  return "(" + text + (shape.size() == 1 ? ",)" : ")");
}

struct Loaded {
  std::vector<int64_t> shape;
  std::vector<double> values;
};

Loaded ReadFinite(const NpzArchive& archive, const std::string& key) {
  if (!archive.Contains(key)) {
    throw AmassError(archive.source() + ": not an AMASS file: no '" + key + "' array");
  }
  const NpyArray array = archive.Read(key);
  Loaded loaded{array.shape, array.ToDoubles()};
  for (size_t i = 0; i < loaded.values.size(); ++i) {
    if (!std::isfinite(loaded.values[i])) {
      throw AmassError(archive.source() + ": '" + key + "' holds a non-finite value at element " +
                       std::to_string(i));
    }
  }
  return loaded;
}

double FrameRate(const NpzArchive& archive) {
  for (const char* key : {"mocap_framerate", "mocap_frame_rate"}) {
    if (!archive.Contains(key)) continue;
    const std::vector<double> values = ReadFinite(archive, key).values;
    if (values.size() != 1 || !(values[0] > 0.0)) {
      throw AmassError(archive.source() + ": '" + key + "' must be one value > 0, got " +
                       std::to_string(values.size()) + " values" +
                       (values.empty() ? "" : " starting " + std::to_string(values[0])));
    }
    return values[0];
  }
  throw AmassError(archive.source() +
                   ": not an AMASS file: no 'mocap_framerate' (or 'mocap_frame_rate') array");
}

}  // namespace

Eigen::Matrix3d ZUpToYUp() {
  Eigen::Matrix3d c;
  c << 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0;
  return c;
}

AmassMotion ImportAmass(const NpzArchive& archive, const AmassImportOptions& options) {
  const std::string& source = archive.source();
  AmassMotion motion;
  motion.source_fps = FrameRate(archive);
  if (!std::isfinite(options.target_fps)) {
    throw AmassError(source + ": target_fps must be finite, got " +
                     std::to_string(options.target_fps));
  }
  const Loaded poses_array = ReadFinite(archive, "poses");
  const Loaded trans_array = ReadFinite(archive, "trans");
  const std::vector<int64_t>& poses_shape = poses_array.shape;
  const std::vector<int64_t>& trans_shape = trans_array.shape;
  const std::vector<double>& poses = poses_array.values;
  const std::vector<double>& trans = trans_array.values;
  if (poses_shape.size() != 2 || poses_shape[1] < 3 * kJointCount || poses_shape[0] == 0) {
    throw AmassError(source + ": expected 'poses' of shape (T >= 1, >= " +
                     std::to_string(3 * kJointCount) + "), got " + ShapeText(poses_shape));
  }
  const int64_t frames = poses_shape[0];
  const int64_t width = poses_shape[1];
  if (trans_shape != std::vector<int64_t>{frames, 3}) {
    throw AmassError(source + ": expected 'trans' of shape (" + std::to_string(frames) +
                     ", 3) to match 'poses', got " + ShapeText(trans_shape));
  }
  motion.source_frames = frames;
  if (archive.Contains("betas")) motion.betas = ReadFinite(archive, "betas").values;

  const Eigen::Matrix3d c = ZUpToYUp();
  const Eigen::Vector3d pelvis_offset = options.skeleton.offsets[0];
  std::vector<SmplPose> source_poses(static_cast<size_t>(frames));
  for (int64_t i = 0; i < frames; ++i) {
    SmplPose& pose = source_poses[static_cast<size_t>(i)];
    const double* row = poses.data() + i * width;
    for (int j = 0; j < kJointCount; ++j) {
      pose.local_rotations[j] = MatrixFromAxisAngle(Eigen::Map<const Eigen::Vector3d>(row + 3 * j));
    }
    pose.local_rotations[0] = c * pose.local_rotations[0];
    pose.root_position =
        c * (Eigen::Map<const Eigen::Vector3d>(trans.data() + 3 * i) + pelvis_offset);
  }
  if (options.face_z) {
    const Eigen::Matrix3d turn = RotationY(HeadingAngle(source_poses[0].local_rotations[0]));
    for (SmplPose& pose : source_poses) {
      pose.local_rotations[0] = turn * pose.local_rotations[0];
      pose.root_position = turn * pose.root_position;
    }
  }
  for (SmplPose& pose : source_poses) SyncQuaternions(&pose);
  motion.fps = options.target_fps > 0.0 ? options.target_fps : motion.source_fps;
  motion.poses = ResampleMotion(source_poses, motion.source_fps, motion.fps);
  // Positions after resampling, so that in-between frames get exact kinematics too.
  for (SmplPose& pose : motion.poses) {
    ForwardKinematics(options.skeleton, pose.root_position, pose.local_rotations, &pose.positions);
    pose.fk_positions = pose.positions;
  }
  return motion;
}

AmassMotion ImportAmass(const std::string& npz_path, const AmassImportOptions& options) {
  return ImportAmass(NpzArchive::Open(npz_path), options);
}

}  // namespace kinema::model
