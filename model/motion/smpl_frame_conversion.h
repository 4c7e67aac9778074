// A decoded SMPL pose as the SmplFrame message carries it (msgs/smpl_frame.h), and back.
//
// Only the pose fields are written (root translation and orientation, the 22 local rotations
// as unit quaternions, the 22 global joint positions of route A, i.e. the model's own position
// channels); stream id, sequence number, indices and timestamps are the caller's.
#pragma once

#include "model/motion/smpl_body.h"
#include "msgs/smpl_frame.h"

namespace kinema::model {

void PoseToSmplFrame(const SmplPose& pose, msgs::SmplFrame* frame);

// The pose a frame carries: root_position = root_translation, local_quaternions (normalised,
// w >= 0) and local_rotations from local_rotations, root_orientation = local rotation 0 (SMPL's
// global_orient; the message says the two are equal), positions = joint_positions;
// fk_positions stay zero. What the BVH exporter (model/motion/bvh.h) needs from a recording.
SmplPose SmplFrameToPose(const msgs::SmplFrame& frame);

}  // namespace kinema::model
