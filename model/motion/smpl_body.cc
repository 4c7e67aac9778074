#include "model/motion/smpl_body.h"

#include "model/motion/rotation.h"

namespace kinema::model {

using msgs::kSmplMirror;
using msgs::kSmplParents;

SmplPose::SmplPose()
    : root_position(Eigen::Vector3d::Zero()), root_orientation(Eigen::Matrix3d::Identity()) {
  local_quaternions.fill(Eigen::Quaterniond::Identity());
  local_rotations.fill(Eigen::Matrix3d::Identity());
  positions.fill(Eigen::Vector3d::Zero());
  fk_positions.fill(Eigen::Vector3d::Zero());
}

Skeleton NeutralSkeleton() {
  Skeleton skeleton;
  for (int j = 0; j < kJointCount; ++j) {
    const auto& o = msgs::kSmplRestOffsets[j];
    skeleton.offsets[j] = Eigen::Vector3d(o[0], o[1], o[2]);
  }
  return skeleton;
}

void ForwardKinematics(const Skeleton& skeleton, const Eigen::Vector3d& root_position,
                       const JointRotations& local_rotations, JointPositions* positions,
                       JointRotations* global_rotations) {
  JointRotations local_global;
  JointRotations& g = global_rotations != nullptr ? *global_rotations : local_global;
  JointPositions& p = *positions;
  g[0] = local_rotations[0];
  p[0] = root_position;
  for (int j = 1; j < kJointCount; ++j) {
    const int parent = kSmplParents[j];
    p[j] = p[parent] + g[parent] * skeleton.offsets[j];
    g[j] = g[parent] * local_rotations[j];
  }
}

Skeleton MeasureSkeleton(const SmplPose& pose, const Skeleton& pelvis_from) {
  JointRotations g;
  g[0] = pose.local_rotations[0];
  Skeleton skeleton;
  skeleton.offsets[0] = pelvis_from.offsets[0];
  for (int j = 1; j < kJointCount; ++j) {
    const int parent = kSmplParents[j];
    skeleton.offsets[j] = g[parent].transpose() * (pose.positions[j] - pose.positions[parent]);
    g[j] = g[parent] * pose.local_rotations[j];
  }
  return skeleton;
}

SmplPose MirrorPose(const SmplPose& pose) {
  const Eigen::Vector3d s(-1.0, 1.0, 1.0);
  const auto mirror_vector = [&s](const Eigen::Vector3d& v) -> Eigen::Vector3d {
    return s.cwiseProduct(v);
  };
  const auto mirror_matrix = [&s](const Eigen::Matrix3d& r) -> Eigen::Matrix3d {
    return s.asDiagonal() * r * s.asDiagonal();
  };
  SmplPose out;
  out.root_position = mirror_vector(pose.root_position);
  for (int j = 0; j < kJointCount; ++j) {
    const int m = kSmplMirror[j];
    out.local_rotations[j] = mirror_matrix(pose.local_rotations[m]);
    out.positions[j] = mirror_vector(pose.positions[m]);
    out.fk_positions[j] = mirror_vector(pose.fk_positions[m]);
  }
  SyncQuaternions(&out);
  return out;
}

void SyncQuaternions(SmplPose* pose) {
  for (int j = 0; j < kJointCount; ++j) {
    pose->local_quaternions[j] = QuaternionFromMatrix(pose->local_rotations[j]);
  }
  pose->root_orientation = pose->local_rotations[0];
}

}  // namespace kinema::model
