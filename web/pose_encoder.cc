#include "web/pose_encoder.h"

#include <mujoco/mujoco.h>

#include "retarget/ik/rotation.h"
#include "web/binary_writer.h"

namespace kinema::web {

PoseEncoder::PoseEncoder(const retarget::RobotModel& robot)
    : robot_(robot), data_(retarget::MakeData(robot.model())) {}

std::string PoseEncoder::RobotPose(const msgs::RobotFrame& frame) {
  robot_.FrameToQpos(frame, data_->qpos);
  mj_kinematics(&robot_.model(), data_.get());
  return Encode(frame.stream, frame.frame, frame.residual);
}

std::string PoseEncoder::RestPose() {
  const mjModel& m = robot_.model();
  std::copy(m.qpos0, m.qpos0 + m.nq, data_->qpos);
  mj_kinematics(&m, data_.get());
  return Encode("", 0, 0.0f);
}

std::string PoseEncoder::Encode(const std::string& stream, uint64_t frame, float residual) {
  const mjModel& m = robot_.model();
  const int bodies = m.nbody - 1;
  BinaryWriter w(24 + stream.size() + 28 * static_cast<size_t>(bodies));
  w.U32(static_cast<uint32_t>(BinaryKind::kRobotPose));
  w.U32(static_cast<uint32_t>(bodies));
  w.U32(static_cast<uint32_t>(frame));
  w.U32(static_cast<uint32_t>(stream.size()));
  w.F32(residual);
  w.PaddedText(stream);
  for (int b = 1; b < m.nbody; ++b) {
    for (int i = 0; i < 3; ++i) w.F32(static_cast<float>(data_->xpos[3 * b + i]));
    for (int i = 0; i < 4; ++i) w.F32(static_cast<float>(data_->xquat[4 * b + i]));
  }
  return w.Take();
}

namespace {

Eigen::Vector3f InRobotAxes(const float* smpl) {
  return retarget::ik::SmplToRobot().cast<float>() * Eigen::Vector3f(smpl[0], smpl[1], smpl[2]);
}

}  // namespace

std::array<float, 2> SmplOrigin(const msgs::SmplFrame& frame) {
  const Eigen::Vector3f root = InRobotAxes(frame.root_translation.data());
  return {root.x(), root.y()};
}

std::string SmplPose(const msgs::SmplFrame& frame, const std::array<float, 2>& origin) {
  BinaryWriter w(24 + frame.stream.size() + 12 * msgs::kSmplJointCount);
  w.U32(static_cast<uint32_t>(BinaryKind::kSmplPose));
  w.U32(static_cast<uint32_t>(msgs::kSmplJointCount));
  w.U32(static_cast<uint32_t>(frame.frame));
  w.U32(static_cast<uint32_t>(frame.stream.size()));
  w.U32(frame.segment);
  w.PaddedText(frame.stream);
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    const Eigen::Vector3f p = InRobotAxes(frame.joint_positions.data() + 3 * j);
    w.F32(p.x() - origin[0]);
    w.F32(p.y() - origin[1]);
    w.F32(p.z());
  }
  return w.Take();
}

}  // namespace kinema::web
