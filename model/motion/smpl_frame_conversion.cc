#include "model/motion/smpl_frame_conversion.h"

#include <algorithm>

#include "model/motion/rotation.h"
#include "msgs/smpl_kinematics.h"

namespace kinema::model {

namespace {

// Writes the root and the rotations; the positions are the caller's.
void RotationsToSmplFrame(const SmplPose& pose, msgs::SmplFrame* frame) {
  for (int k = 0; k < 3; ++k)
    frame->root_translation[k] = static_cast<float>(pose.root_position[k]);
  const Eigen::Quaterniond root = QuaternionFromMatrix(pose.root_orientation);
  frame->root_orientation = {static_cast<float>(root.w()), static_cast<float>(root.x()),
                             static_cast<float>(root.y()), static_cast<float>(root.z())};
  for (int j = 0; j < kJointCount; ++j) {
    const Eigen::Quaterniond& q = pose.local_quaternions[j];
    frame->local_rotations[4 * j + 0] = static_cast<float>(q.w());
    frame->local_rotations[4 * j + 1] = static_cast<float>(q.x());
    frame->local_rotations[4 * j + 2] = static_cast<float>(q.y());
    frame->local_rotations[4 * j + 3] = static_cast<float>(q.z());
  }
}

}  // namespace

void PoseToSmplFrame(const SmplPose& pose, msgs::SmplFrame* frame) {
  RotationsToSmplFrame(pose, frame);
  frame->joint_positions = msgs::SmplForwardKinematics(
      frame->root_translation, frame->root_orientation, frame->local_rotations);
}

void PoseToSmplFrame(const SmplPose& pose, const Skeleton& skeleton, msgs::SmplFrame* frame) {
  RotationsToSmplFrame(pose, frame);
  msgs::SmplOffsets offsets;
  for (int j = 0; j < kJointCount; ++j) {
    for (int k = 0; k < 3; ++k) offsets[j][k] = skeleton.offsets[j][k];
  }
  frame->joint_positions = msgs::SmplForwardKinematics(
      frame->root_translation, frame->root_orientation, frame->local_rotations, offsets);
}

double NeutralSkeletonLift(const SmplPose& pose) {
  JointPositions neutral;
  ForwardKinematics(NeutralSkeleton(), pose.root_position, pose.local_rotations, &neutral);
  double own_lowest = pose.positions[0].y(), neutral_lowest = neutral[0].y();
  for (int j = 1; j < kJointCount; ++j) {
    own_lowest = std::min(own_lowest, pose.positions[j].y());
    neutral_lowest = std::min(neutral_lowest, neutral[j].y());
  }
  return own_lowest - neutral_lowest;
}

SmplPose SmplFrameToPose(const msgs::SmplFrame& frame) {
  SmplPose pose;
  for (int k = 0; k < 3; ++k) pose.root_position[k] = frame.root_translation[k];
  for (int j = 0; j < kJointCount; ++j) {
    const float* q = &frame.local_rotations[4 * j];
    Eigen::Quaterniond quaternion(q[0], q[1], q[2], q[3]);
    quaternion.normalize();
    if (quaternion.w() < 0) quaternion.coeffs() = -quaternion.coeffs();
    pose.local_quaternions[j] = quaternion;
    pose.local_rotations[j] = quaternion.toRotationMatrix();
    for (int k = 0; k < 3; ++k) pose.positions[j][k] = frame.joint_positions[3 * j + k];
  }
  pose.fk_positions = pose.positions;
  pose.root_orientation = pose.local_rotations[0];
  return pose;
}

}  // namespace kinema::model
