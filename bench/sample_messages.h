// Realistic messages for the msgs benchmarks (msgs_bench, transport_latency): a synthetic walk
// with non-trivial floats and unit quaternions, rather than zeros and identities that msgpack
// or the branch predictor could make look cheaper than real traffic.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "msgs/smpl_kinematics.h"

namespace kinema::bench {

constexpr double kPi = 3.14159265358979323846;

// Frame `index` of a 30 fps walk on stream `stream`: each joint swings about its own axis by up
// to 0.5 rad, the pelvis moves forward at 1.2 m/s, positions are the posed neutral skeleton.
inline msgs::SmplFrame WalkFrame(uint64_t index, const std::string& stream = "bench-walk") {
  msgs::SmplFrame f;
  f.stream = stream;
  f.seq = index;
  f.frame = index;
  const double t = static_cast<double>(index) / 30.0;
  f.t_wall_ns = 1'765'500'000'000'000'000 + static_cast<int64_t>(t * 1e9);
  f.root_translation = {0.02f * static_cast<float>(std::sin(2.2 * t)), 0.93f,
                        static_cast<float>(1.2 * t)};
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    // A fixed, joint-specific unit axis and a swinging angle.
    const double ax = std::sin(1.0 + j), ay = std::cos(2.0 * j), az = std::sin(0.5 * j + 0.3);
    const double n = std::sqrt(ax * ax + ay * ay + az * az);
    const double half = 0.25 * std::sin(2.0 * kPi * 1.1 * t + j);
    const double s = std::sin(half) / n;
    const float q[4] = {static_cast<float>(std::cos(half)), static_cast<float>(s * ax),
                        static_cast<float>(s * ay), static_cast<float>(s * az)};
    for (int k = 0; k < 4; ++k) f.local_rotations[4 * j + k] = q[k];
  }
  for (int k = 0; k < 4; ++k) f.root_orientation[k] = f.local_rotations[k];
  f.joint_positions =
      msgs::SmplForwardKinematics(f.root_translation, f.root_orientation, f.local_rotations);
  return f;
}

// A start command with the prompt only, or with a 768-float text embedding (sentence-T5 size).
inline msgs::MotionCommand StartCommand(bool with_embedding) {
  msgs::MotionCommand c;
  c.stream = "bench-walk";
  c.text = "a person walks forward, then turns left and waves";
  c.seed = 42;
  c.guidance_scale = 4.0f;
  c.sampling_steps = 50;
  if (with_embedding) {
    std::vector<float> embedding(768);
    for (size_t i = 0; i < embedding.size(); ++i) embedding[i] = 0.05f * std::sin(0.37f * i);
    c.embedding = std::move(embedding);
  }
  return c;
}

constexpr int kRobotJoints = 29;  // Unitree G1

inline msgs::RobotDescription G1Description() {
  msgs::RobotDescription d;
  d.robot = "unitree_g1";
  for (int i = 0; i < kRobotJoints; ++i) {
    d.joint_names.push_back("joint_" + std::to_string(i) + "_pitch_joint");
    d.lower_limits.push_back(-2.5f + 0.1f * (i % 5));
    d.upper_limits.push_back(2.7f - 0.07f * (i % 3));
  }
  d.root_body = "pelvis";
  d.model_hash = "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08";
  return d;
}

inline msgs::RobotFrame G1Frame(uint64_t index) {
  msgs::RobotFrame f;
  f.stream = "bench-walk";
  f.seq = f.source_seq = f.frame = index;
  f.root_position = {static_cast<float>(1.2 * index / 30.0), 0.0f, 0.79f};
  f.root_orientation = {0.9987503f, 0.0f, 0.0f, 0.0499792f};
  for (int i = 0; i < kRobotJoints; ++i) {
    f.joint_positions.push_back(0.4f * std::sin(0.1f * index + i));
    f.joint_velocities.push_back(1.3f * std::cos(0.1f * index + i));
  }
  f.residual = 0.0041f;
  f.model_hash = G1Description().model_hash;
  return f;
}

inline msgs::NodeStatus RetargetStatus() {
  msgs::NodeStatus s;
  s.node = "retarget";
  s.pid = 4242;
  s.state = msgs::NodeState::kRunning;
  s.uptime_s = 3600.25;
  s.seq = 3600;
  s.counters = {108000, 108000, 3, 1, {}};
  s.last_errors = {{"decode", "smpl_frame.pos: expected an array of 66 numbers"}};
  s.endpoint = "ipc:///tmp/kinema/retarget.pub";
  s.topics = {"robot/description", "robot/frame", "retarget/status"};
  return s;
}

inline msgs::SimReport FinalReport() {
  msgs::SimReport r;
  r.stream = "bench-walk";
  r.frames = 300;
  r.final = true;
  r.metrics = {{"max_penetration_m", 0.0035}, {"foot_slide_mps", 0.021}, {"com_margin_m", 0.04}};
  r.checks = {{"penetration", true}, {"foot_slide", true}, {"balance", true}};
  return r;
}

}  // namespace kinema::bench
