#include "sim/frame_input.h"

#include <cmath>
#include <cstring>

namespace kinema::sim {

const char* RejectionName(Rejection reason) {
  switch (reason) {
    case Rejection::kHashMismatch:
      return "hash_mismatch";
    case Rejection::kJointCount:
      return "joint_count";
    case Rejection::kNonFinite:
      return "non_finite";
    case Rejection::kBadQuaternion:
      return "bad_quaternion";
    case Rejection::kOutOfOrder:
      return "out_of_order";
  }
  return "?";
}

void InputCounters::Count(Rejection reason) {
  switch (reason) {
    case Rejection::kHashMismatch:
      ++hash_mismatch;
      break;
    case Rejection::kJointCount:
      ++joint_count;
      break;
    case Rejection::kNonFinite:
      ++non_finite;
      break;
    case Rejection::kBadQuaternion:
      ++bad_quaternion;
      break;
    case Rejection::kOutOfOrder:
      ++out_of_order;
      break;
  }
}

uint64_t InputCounters::rejected() const {
  return hash_mismatch + joint_count + non_finite + bad_quaternion + out_of_order + decode_errors;
}

double InputCounters::loss_fraction() const {
  const uint64_t expected = accepted + missing;
  return expected == 0 ? 0.0 : static_cast<double>(missing + late) / static_cast<double>(expected);
}

std::optional<Rejection> FrameConverter::ToQpos(const msgs::RobotFrame& frame, double* qpos) const {
  if (!robot_.AcceptsHash(frame.model_hash)) return Rejection::kHashMismatch;
  if (frame.joint_positions.size() != robot_.joints().size()) return Rejection::kJointCount;
  double root[3], quat[4];
  for (int k = 0; k < 3; ++k) root[k] = frame.root_position[k];
  for (int k = 0; k < 4; ++k) quat[k] = frame.root_orientation[k];
  const std::vector<SimJoint>& joints = robot_.joints();
  // Joint values are copied straight into qpos below, after the common checks.
  for (float v : frame.joint_positions) {
    if (!std::isfinite(v)) return Rejection::kNonFinite;
  }
  std::optional<Rejection> result = ToQpos(root, quat, nullptr, joints.size(), qpos);
  if (result) return result;
  for (size_t i = 0; i < joints.size(); ++i) qpos[joints[i].qpos] = frame.joint_positions[i];
  return std::nullopt;
}

std::optional<Rejection> FrameConverter::ToQpos(const double* root_position,
                                                const double* root_quaternion, const double* joints,
                                                size_t joint_count, double* qpos) const {
  const std::vector<SimJoint>& robot_joints = robot_.joints();
  if (joint_count != robot_joints.size()) return Rejection::kJointCount;
  double norm2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(root_position[k])) return Rejection::kNonFinite;
  }
  for (int k = 0; k < 4; ++k) {
    if (!std::isfinite(root_quaternion[k])) return Rejection::kNonFinite;
    norm2 += root_quaternion[k] * root_quaternion[k];
  }
  if (joints != nullptr) {
    for (size_t i = 0; i < joint_count; ++i) {
      if (!std::isfinite(joints[i])) return Rejection::kNonFinite;
    }
  }
  const double norm = std::sqrt(norm2);
  if (std::abs(norm - 1.0) > 1e-3) return Rejection::kBadQuaternion;

  std::memcpy(qpos, robot_.qpos0().data(), sizeof(double) * robot_.qpos0().size());
  const int root = robot_.root_qpos();
  for (int k = 0; k < 3; ++k) qpos[root + k] = root_position[k];
  for (int k = 0; k < 4; ++k) qpos[root + 3 + k] = root_quaternion[k] / norm;
  if (joints != nullptr) {
    for (size_t i = 0; i < joint_count; ++i) qpos[robot_joints[i].qpos] = joints[i];
  }
  return std::nullopt;
}

}  // namespace kinema::sim
