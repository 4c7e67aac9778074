// The SMPL body skeleton: 22 joints, their order, parents and neutral rest offsets.
//
// This table is part of the wire contract: SmplFrame carries one rotation and one position per
// joint in exactly this order. Conventions (see ../shared/REPRESENTATION.md): Y up, the body
// faces +Z in the rest pose, metres.
#pragma once

#include <array>
#include <optional>
#include <string_view>

namespace kinema::msgs {

inline constexpr int kSmplJointCount = 22;

// Joint indices in SMPL order.
enum SmplJoint : int {
  kPelvis = 0,
  kLeftHip = 1,
  kRightHip = 2,
  kSpine1 = 3,
  kLeftKnee = 4,
  kRightKnee = 5,
  kSpine2 = 6,
  kLeftAnkle = 7,
  kRightAnkle = 8,
  kSpine3 = 9,
  kLeftFoot = 10,
  kRightFoot = 11,
  kNeck = 12,
  kLeftCollar = 13,
  kRightCollar = 14,
  kHead = 15,
  kLeftShoulder = 16,
  kRightShoulder = 17,
  kLeftElbow = 18,
  kRightElbow = 19,
  kLeftWrist = 20,
  kRightWrist = 21,
};

// snake_case names in SMPL order ("pelvis", "left_hip", ...).
extern const std::array<std::string_view, kSmplJointCount> kSmplJointNames;

// Parent of each joint; -1 for the pelvis. Every parent index is smaller than its child's, so a
// forward pass over the array visits parents first.
extern const std::array<int, kSmplJointCount> kSmplParents;

// Neutral rest offset of each joint from its parent, metres, [x, y, z] (Y up, facing +Z). The
// pelvis row is the pelvis position relative to the body-model origin. A generated stream's
// SmplFrame joint positions are this skeleton posed by the frame's rotations
// (msgs/smpl_kinematics.h); a real body differs by a few centimetres.
extern const std::array<std::array<double, 3>, kSmplJointCount> kSmplRestOffsets;

// The joint mirrored left/right (left_hip <-> right_hip; the spine maps to itself).
extern const std::array<int, kSmplJointCount> kSmplMirror;

// Offsets of the hand (palm) ends from the wrists, metres; BVH "End Site" of the wrists.
inline constexpr std::array<double, 3> kSmplLeftHandEnd = {0.084042, -0.008162, -0.014945};
inline constexpr std::array<double, 3> kSmplRightHandEnd = {-0.084622, -0.006117, -0.010315};

// Index of a joint name, or nullopt if it is not an SMPL body joint name.
std::optional<int> SmplJointIndex(std::string_view name);

}  // namespace kinema::msgs
