// Forward kinematics of the SMPL body (msgs/smpl_skeleton.h): the global joint positions a
// SmplFrame carries (its `pos`), computed from its root position, root rotation and the 22
// parent-relative rotations on the stream's skeleton (the neutral one unless said otherwise).
// Plain C++, for any client of the wire contract.
#pragma once

#include <array>

#include "msgs/smpl_skeleton.h"

namespace kinema::msgs {

// Rest offsets of a skeleton, as kSmplRestOffsets: [22][x, y, z] m, joint j from its parent in
// the parent's frame (row 0, the pelvis from the body-model origin, is not used here).
using SmplOffsets = std::array<std::array<double, 3>, kSmplJointCount>;

// Global joint positions [22][x, y, z] (world, m) of the skeleton `offsets` posed by:
//   root_translation  the pelvis position, world, m
//   root_orientation  the pelvis rotation, world, quaternion (w, x, y, z)
//   local_rotations   [22][w, x, y, z]: each joint's rotation relative to its parent; joint 0's
//                     entry is not read (the message has it equal to root_orientation)
// With G the global rotations:
//   p[0] = root_translation;  G[0] = R(root_orientation)
//   p[j] = p[parent] + G[parent] * offsets[j];  G[j] = G[parent] * R(local j)  (j >= 1)
// Quaternions are normalised before use (a zero one counts as the identity; NaN stays NaN). The
// chain runs in double and is rounded to float once, so p[0] equals root_translation exactly and
// every bone keeps its rest length to float precision.
std::array<float, 3 * kSmplJointCount> SmplForwardKinematics(
    const std::array<float, 3>& root_translation, const std::array<float, 4>& root_orientation,
    const std::array<float, 4 * kSmplJointCount>& local_rotations,
    const SmplOffsets& offsets = kSmplRestOffsets);

}  // namespace kinema::msgs
