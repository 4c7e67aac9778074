// The SMPL body (22 joints of msgs/smpl_skeleton.h) in Eigen: one decoded pose, a skeleton of
// rest offsets, forward kinematics, measuring a body's own offsets, and the left/right mirror.
//
// Frames and units: world Y up, the body facing +Z at rest, metres, radians. Rotation and
// quaternion conventions are those of model/motion/rotation.h.
//
// Everything here is allocation-free (fixed-size arrays) and thread-compatible: distinct
// objects may be used from distinct threads.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "msgs/smpl_skeleton.h"

namespace kinema::model {

inline constexpr int kJointCount = msgs::kSmplJointCount;  // 22

using JointRotations = std::array<Eigen::Matrix3d, kJointCount>;       // [22] 3x3 rotations
using JointQuaternions = std::array<Eigen::Quaterniond, kJointCount>;  // [22] unit, w >= 0
using JointPositions = std::array<Eigen::Vector3d, kJointCount>;       // [22] world xyz, m

// One frame of SMPL body motion. Default-constructed: rest pose at the world origin (identity
// rotations, zero positions).
struct SmplPose {
  SmplPose();

  // World position of the pelvis (joint 0), m. Decoded: the x/z path summed from the root
  // velocities and the height (y) of joint 0 in the position channels.
  Eigen::Vector3d root_position;
  // Global rotation of the pelvis (pelvis frame -> world), with the heading. Equal to
  // local_rotations[0]; kept as its own field for readability.
  Eigen::Matrix3d root_orientation;
  // [22] Local (parent-relative) rotations, joint frame -> parent frame; [0] is the global root
  // orientation (SMPL's global_orient). The same rotations twice: quaternions and matrices.
  JointQuaternions local_quaternions;
  JointRotations local_rotations;
  // [22] Global joint positions, world, m: route A, from the 272 position channels (carries the
  // clip's true body shape). The encoder reads this field.
  JointPositions positions;
  // [22] Global joint positions, world, m: route B, forward kinematics of the rotations with a
  // skeleton's rest offsets. Filled by the decoder when DecoderConfig::forward_kinematics.
  JointPositions fk_positions;
};

// Rest offsets of a body. offsets[j] (j >= 1) is joint j's position relative to its parent in
// the rest pose, in the parent's frame (= world axes at rest), m. offsets[0] is the pelvis
// relative to the body-model origin (used by importers that start from SMPL `trans`, and by the
// BVH root OFFSET); forward kinematics from a pelvis position does not use it.
struct Skeleton {
  std::array<Eigen::Vector3d, kJointCount> offsets;  // [22] m
};

// The neutral SMPL skeleton of msgs::kSmplRestOffsets (../shared/REPRESENTATION.md).
Skeleton NeutralSkeleton();

// Forward kinematics: global positions from the pelvis position and local rotations.
//   p[0] = root_position; G[0] = local_rotations[0];
//   p[j] = p[parent] + G[parent] * offsets[j];  G[j] = G[parent] * local_rotations[j].
// `global_rotations` may be null; otherwise it receives G. (A SmplFrame's joint positions are the
// same chain from its float quaternions, msgs::SmplForwardKinematics, which PoseToSmplFrame
// uses.)
void ForwardKinematics(const Skeleton& skeleton, const Eigen::Vector3d& root_position,
                       const JointRotations& local_rotations, JointPositions* positions,
                       JointRotations* global_rotations = nullptr);

// A body's own rest offsets from one posed frame: offsets[j] = G[parent]^T (p[j] - p[parent]),
// which inverts ForwardKinematics exactly for any rigid skeleton (SMPL joint positions are).
// Reads pose.local_rotations and pose.positions. offsets[0] cannot be measured from joint
// positions alone and is copied from `pelvis_from`.
Skeleton MeasureSkeleton(const SmplPose& pose, const Skeleton& pelvis_from = NeutralSkeleton());

// The left/right mirror across the world x = 0 plane (x -> -x), as the 272 data set's "M" clips:
// joint j takes the mirrored joint's values (msgs::kSmplMirror); positions p -> S p and rotations
// R -> S R S with S = diag(-1, 1, 1). Every field is mirrored; quaternions are re-derived.
SmplPose MirrorPose(const SmplPose& pose);

// Recomputes local_quaternions from local_rotations and copies local_rotations[0] into
// root_orientation (for code that fills the matrices itself).
void SyncQuaternions(SmplPose* pose);

}  // namespace kinema::model
