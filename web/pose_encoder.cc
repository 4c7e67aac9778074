#include "web/pose_encoder.h"

#include <mujoco/mujoco.h>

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

std::array<float, 2> SmplOrigin(const msgs::SmplFrame& frame) {
  // Robot axes from SMPL's: x = z, y = x, z = y (a rotation: the axes cycle).
  return {frame.root_translation[2], frame.root_translation[0]};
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
    const float* p = frame.joint_positions.data() + 3 * j;
    w.F32(p[2] - origin[0]);
    w.F32(p[0] - origin[1]);
    w.F32(p[1]);
  }
  return w.Take();
}

}  // namespace kinema::web
