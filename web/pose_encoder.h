// Per-frame binary messages for the page (web/README.md): every body's world pose from forward
// kinematics of a robot frame, and the SMPL skeleton of a motion frame in the robot's axes.
#pragma once

#include <array>
#include <string>

#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "retarget/mujoco_model.h"
#include "retarget/robot_model.h"

namespace kinema::web {

class PoseEncoder {
 public:
  // `robot` must outlive the encoder.
  explicit PoseEncoder(const retarget::RobotModel& robot);

  // robot_pose of `frame`. Throws std::invalid_argument when the frame is not for this model
  // (joint count or model hash).
  std::string RobotPose(const msgs::RobotFrame& frame);
  // robot_pose of the model's rest pose (qpos0), stream "".
  std::string RestPose();

 private:
  std::string Encode(const std::string& stream, uint64_t frame, float residual);

  const retarget::RobotModel& robot_;
  retarget::UniqueMjData data_;
};

// smpl_pose of `frame`: joint positions turned from SMPL's axes (Y up, facing +Z) into the
// robot's (Z up, facing +X), less `origin` (x, y in the robot's axes: the stream's first root
// position).
std::string SmplPose(const msgs::SmplFrame& frame, const std::array<float, 2>& origin);

// The root position of `frame` in the robot's axes, x and y: a stream's `origin` for SmplPose.
std::array<float, 2> SmplOrigin(const msgs::SmplFrame& frame);

}  // namespace kinema::web
