// RobotDescription (retarget node, robot/description, latched) and RobotFrame (robot/frame).
//
// Robot axes: metres, radians, right-handed, Z up (MuJoCo's convention), the robot facing +X
// in its zero pose. Joint values follow the description's joint order, JointState style: the
// names are sent once (latched) and every frame carries only values.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "msgs/limits.h"

namespace kinema::msgs {

struct RobotDescription {
  static constexpr char kType[] = "robot_description";
  static constexpr uint64_t kVersion = 1;

  std::string robot;                     // e.g. "kinema_humanoid", "unitree_g1"
  std::vector<std::string> joint_names;  // [n] actuated joints, in the order frames use
  std::vector<float> lower_limits;       // [n] rad (or m for slide joints)
  std::vector<float> upper_limits;       // [n] rad, >= lower
  std::string root_body;                 // the floating-base body, e.g. "pelvis"
  std::string axes = "z_up";             // axis convention of frames; always "z_up" in v1
  // Hash of the model file (hex) the frames are computed for: a subscriber matches frames to
  // the description with it (RobotFrame::model_hash).
  std::string model_hash;
  uint64_t seq = 0;          // re-publication counter
  int64_t t_wall_ns = 0;     // when published, ns since the Unix epoch
  uint64_t incarnation = 0;  // the publishing process (see SmplFrame::incarnation)
};

// Wire keys: type v robot joints lower upper root_body axes model_hash seq t_wall.
std::string Encode(const RobotDescription& description);
// Throws DecodeError: lengths of joints/lower/upper differ, lower > upper, non-finite limits,
// more than kMaxRobotJoints joints, empty names.
RobotDescription DecodeRobotDescription(std::string_view bytes);

struct RobotFrame {
  static constexpr char kType[] = "robot_frame";
  static constexpr uint64_t kVersion = 1;

  std::string stream;            // stream id of the source motion
  uint64_t seq = 0;              // publisher's message counter on this topic
  uint64_t source_seq = 0;       // seq of the SmplFrame this frame was computed from
  uint64_t frame = 0;            // frame index in the stream
  int64_t t_mono_ns = 0;         // publisher's steady clock at publication, ns
  int64_t t_wall_ns = 0;         // wall clock of the frame's nominal time, ns since the epoch
  int64_t source_t_mono_ns = 0;  // the SmplFrame's t_mono: end-to-end latency on one host
  std::array<float, 3> root_position{};               // floating base in world, m, Z up
  std::array<float, 4> root_orientation{1, 0, 0, 0};  // floating base rotation, (w, x, y, z)
  std::vector<float> joint_positions;                 // [n] rad, description order
  std::vector<float> joint_velocities;                // [n] rad/s, description order
  float residual = 0.0f;   // IK residual of this frame: RMS position error of the targets, m
  std::string model_hash;  // equals the RobotDescription::model_hash it was computed for
  bool end_of_stream = false;
  // Why the stream ended, on its end-of-stream frame: the source's end_reason, or
  // "producer lost: ..." when the source stream stopped without an end.
  std::string end_reason;
  uint64_t incarnation = 0;  // the publishing process (see SmplFrame::incarnation)
};

// Wire keys: type v stream seq source_seq frame t_mono t_wall source_t_mono root_pos root_rot
// q qd residual model_hash eos [end_reason] incarnation.
std::string Encode(const RobotFrame& frame);
// Throws DecodeError: q and qd of different lengths, NaN/Inf, a non-unit root quaternion.
RobotFrame DecodeRobotFrame(std::string_view bytes);

}  // namespace kinema::msgs
