// SmplFrame: one frame of SMPL body motion, generation node -> retarget node (motion/smpl).
//
// Axes and units as in REPRESENTATION.md: metres, radians, right-handed, Y up; at the first
// frame of a stream the body faces +Z. Quaternions are (w, x, y, z), unit norm.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "msgs/smpl_skeleton.h"

namespace kinema::msgs {

struct SmplFrame {
  static constexpr char kType[] = "smpl_frame";
  static constexpr uint64_t kVersion = 1;

  std::string stream;     // stream id, chosen by the client that started the stream
  uint64_t seq = 0;       // publisher's message counter on this topic; a gap means a loss
  uint64_t frame = 0;     // frame index in the stream, from 0
  uint32_t segment = 0;   // prompt index in the stream: 0 for "start", +1 per "append"
  int64_t t_mono_ns = 0;  // publisher's steady clock at publication, ns (latency, same host)
  int64_t t_wall_ns = 0;  // wall clock of the frame's nominal time, ns since the Unix epoch
  float fps = 30.0f;      // frame rate of the stream, Hz

  std::array<float, 3> root_translation{};            // pelvis position, world, m
  std::array<float, 4> root_orientation{1, 0, 0, 0};  // pelvis rotation, world, (w,x,y,z)
  // [22][w, x, y, z]: each joint's rotation relative to its parent, SMPL joint order
  // (kSmplJointNames). Joint 0's parent is the world, so it equals root_orientation.
  std::array<float, 4 * kSmplJointCount> local_rotations{};
  // [22][x, y, z]: global joint positions, world, m: the stream's rigid skeleton (the neutral
  // one for generated streams) posed by root_translation, root_orientation and local_rotations
  // (SmplForwardKinematics in msgs/smpl_kinematics.h), so joint 0 is at root_translation and
  // the bones keep their lengths.
  std::array<float, 3 * kSmplJointCount> joint_positions{};
  bool end_of_stream = false;  // the last frame of the stream
  // Why the stream ended, on its end-of-stream frame: empty for an end the client asked for or
  // the motion reached, otherwise e.g. "replaced", "failed: ...", "shutdown".
  std::string end_reason;
  // The publishing process: random at its start (msgs/incarnation.h), so a subscriber tells a
  // publisher's restart (seq starts again) from a gap. 0 when the sender did not say.
  uint64_t incarnation = 0;
};

// Wire keys: type v stream seq frame segment t_mono t_wall fps root_pos root_rot rot pos eos
// [end_reason] incarnation.
std::string Encode(const SmplFrame& frame);
// Throws DecodeError (msgs/decode_error.h): missing keys, wrong types or lengths, NaN/Inf,
// quaternions whose norm is not 1 (±1e-3), a stream id longer than 256 bytes, a newer version.
SmplFrame DecodeSmplFrame(std::string_view bytes);

}  // namespace kinema::msgs
