// A decoded SMPL pose as the SmplFrame message carries it (msgs/smpl_frame.h), and back.
//
// Only the pose fields are written (root translation and orientation, the 22 local rotations
// as unit quaternions, and the 22 global joint positions: the forward kinematics of those on the
// stream's skeleton, msgs::SmplForwardKinematics); stream id, sequence number, indices and
// timestamps are the caller's.
#pragma once

#include "model/motion/smpl_body.h"
#include "msgs/smpl_frame.h"

namespace kinema::model {

// Reads pose.root_position, pose.root_orientation and pose.local_quaternions; not
// pose.positions (the position channels: a generated stream's carry the model's noise) nor
// pose.fk_positions: the frame's joint_positions are computed from the rotations written into
// it, on `skeleton` (the neutral one by default; a motion file's subject has its own, see
// model/motion/motion_input.h), so that every frame is the same rigid body with joint 0 at the
// root.
void PoseToSmplFrame(const SmplPose& pose, msgs::SmplFrame* frame);
void PoseToSmplFrame(const SmplPose& pose, const Skeleton& skeleton, msgs::SmplFrame* frame);

// How far the neutral skeleton must move up (> 0) or down to stand where the pose's own body
// stands: the lowest joint of pose.positions (the position channels: the data's or the model's
// body, a few per cent taller or shorter than the neutral one) minus the lowest joint of the
// neutral skeleton posed by pose.local_rotations at pose.root_position. A stream adds the lift
// of its first frame to the root height of every frame before PoseToSmplFrame: one constant, so
// the motion stays rigid and continuous, and the frames' body stands on the floor that the
// decoded body stood on instead of floating or sinking by the difference in leg length.
double NeutralSkeletonLift(const SmplPose& pose);

// The pose a frame carries: root_position = root_translation, local_quaternions (normalised,
// w >= 0) and local_rotations from local_rotations, root_orientation = local rotation 0 (SMPL's
// global_orient; the message says the two are equal), positions = fk_positions =
// joint_positions (forward kinematics on the stream's skeleton). What the BVH exporter
// (model/motion/bvh.h) needs from a recording.
SmplPose SmplFrameToPose(const msgs::SmplFrame& frame);

}  // namespace kinema::model
