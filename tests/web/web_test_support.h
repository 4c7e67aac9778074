// Test support for the web console's tests: the shipped robots (each loaded once per test
// binary), messages of the topics built for them, and readers of the page's binary messages
// written from web/README.md alone (not from web/binary_writer.h), so that the tests check the
// contract a page is written against.
//
// Needs the KINEMA_SOURCE_DIR compile definition.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "retarget/robot_model.h"

namespace kinema::web::testing {

inline std::string RobotsDir() { return std::string(KINEMA_SOURCE_DIR) + "/assets/robots"; }
inline std::string G1Dir() { return RobotsDir() + "/unitree_g1"; }
inline std::string G1Mjcf() { return G1Dir() + "/g1.xml"; }
inline std::string HumanoidDir() { return RobotsDir() + "/kinema_humanoid"; }
inline std::string HumanoidMjcf() { return HumanoidDir() + "/kinema_humanoid.xml"; }

// The Unitree G1 (meshes) and the kinema_humanoid (primitives), compiled once.
inline const retarget::RobotModel& G1() {
  static const retarget::RobotModel model = retarget::RobotModel::Load(G1Mjcf());
  return model;
}
inline const retarget::RobotModel& Humanoid() {
  static const retarget::RobotModel model = retarget::RobotModel::Load(HumanoidMjcf());
  return model;
}

// A robot frame of `robot` at its zero joint configuration, the root at `root`.
inline msgs::RobotFrame ZeroFrame(const retarget::RobotModel& robot, const std::string& stream,
                                  uint64_t frame, std::array<float, 3> root = {0, 0, 0.8f}) {
  msgs::RobotFrame f;
  f.stream = stream;
  f.seq = frame;
  f.frame = frame;
  f.root_position = root;
  f.joint_positions.assign(robot.joints().size(), 0.0f);
  f.joint_velocities.assign(robot.joints().size(), 0.0f);
  f.model_hash = robot.hash();
  f.incarnation = 7;
  return f;
}

// An SMPL frame whose rotations are all the identity and whose joints sit at made-up places.
inline msgs::SmplFrame SmplFrameAt(const std::string& stream, uint64_t frame, uint32_t segment,
                                   std::array<float, 3> root = {0.1f, 0.9f, 0.2f}) {
  msgs::SmplFrame f;
  f.stream = stream;
  f.seq = frame;
  f.frame = frame;
  f.segment = segment;
  f.root_translation = root;
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    f.local_rotations[4 * j] = 1.0f;
    f.joint_positions[3 * j + 0] = root[0] + 0.01f * j;
    f.joint_positions[3 * j + 1] = root[1] + 0.02f * j;
    f.joint_positions[3 * j + 2] = root[2] - 0.03f * j;
  }
  f.incarnation = 9;
  return f;
}

// Reads little-endian values off a binary message; throws std::out_of_range past its end.
class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  uint32_t U32() {
    Need(4);
    uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(bytes_[at_ + i]);
    at_ += 4;
    return v;
  }
  float F32() {
    const uint32_t bits = U32();
    float v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  // `length` bytes of text, then the zero padding to a multiple of 4 (checked to be zeros).
  std::string PaddedText(uint32_t length) {
    const size_t padded = (length + 3u) / 4u * 4u;
    Need(padded);
    std::string text = bytes_.substr(at_, length);
    for (size_t i = length; i < padded; ++i) {
      if (bytes_[at_ + i] != '\0') throw std::runtime_error("stream id padding is not zeros");
    }
    at_ += padded;
    return text;
  }
  size_t left() const { return bytes_.size() - at_; }

 private:
  void Need(size_t n) const {
    if (at_ + n > bytes_.size()) throw std::out_of_range("binary message too short");
  }
  const std::string& bytes_;
  size_t at_ = 0;
};

inline uint32_t KindOf(const std::string& bytes) { return ByteReader(bytes).U32(); }

struct RobotPoseMessage {
  uint32_t bodies = 0, frame = 0, stream_bytes = 0;
  float residual = 0;
  std::string stream;
  std::vector<std::array<float, 7>> poses;  // per body: x y z qw qx qy qz
};

// robot_pose (kind 1); throws when the message is not exactly one.
inline RobotPoseMessage ParseRobotPose(const std::string& bytes) {
  ByteReader r(bytes);
  if (r.U32() != 1) throw std::runtime_error("not a robot_pose");
  RobotPoseMessage m;
  m.bodies = r.U32();
  m.frame = r.U32();
  m.stream_bytes = r.U32();
  m.residual = r.F32();
  m.stream = r.PaddedText(m.stream_bytes);
  for (uint32_t b = 0; b < m.bodies; ++b) {
    std::array<float, 7> pose;
    for (float& v : pose) v = r.F32();
    m.poses.push_back(pose);
  }
  if (r.left() != 0) throw std::runtime_error("robot_pose has bytes after its bodies");
  return m;
}

struct SmplPoseMessage {
  uint32_t joints = 0, frame = 0, stream_bytes = 0, segment = 0;
  std::string stream;
  std::vector<std::array<float, 3>> positions;
};

// smpl_pose (kind 3); throws when the message is not exactly one.
inline SmplPoseMessage ParseSmplPose(const std::string& bytes) {
  ByteReader r(bytes);
  if (r.U32() != 3) throw std::runtime_error("not an smpl_pose");
  SmplPoseMessage m;
  m.joints = r.U32();
  m.frame = r.U32();
  m.stream_bytes = r.U32();
  m.segment = r.U32();
  m.stream = r.PaddedText(m.stream_bytes);
  for (uint32_t j = 0; j < m.joints; ++j) {
    std::array<float, 3> p;
    for (float& v : p) v = r.F32();
    m.positions.push_back(p);
  }
  if (r.left() != 0) throw std::runtime_error("smpl_pose has bytes after its joints");
  return m;
}

struct MeshMessage {
  uint32_t index = 0, vertices = 0, faces = 0;
  std::vector<float> vertex_data;   // [3 V]
  std::vector<uint32_t> face_data;  // [3 F]
};

// mesh (kind 2); throws when the message is not exactly one.
inline MeshMessage ParseMesh(const std::string& bytes) {
  ByteReader r(bytes);
  if (r.U32() != 2) throw std::runtime_error("not a mesh");
  MeshMessage m;
  m.index = r.U32();
  m.vertices = r.U32();
  m.faces = r.U32();
  for (uint32_t i = 0; i < 3 * m.vertices; ++i) m.vertex_data.push_back(r.F32());
  for (uint32_t i = 0; i < 3 * m.faces; ++i) m.face_data.push_back(r.U32());
  if (r.left() != 0) throw std::runtime_error("mesh has bytes after its faces");
  return m;
}

}  // namespace kinema::web::testing
