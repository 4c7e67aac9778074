// Test support: the shared Unitree G1 (../shared/robots/unitree_g1) with the project's G1 sim
// config, and motions built for it (standing, a squat with a wave, impossible ones). Used by
// the sim tests, the sim benchmark and the example report's generator.
//
// Needs KINEMA_SHARED_DIR and KINEMA_SOURCE_DIR compile definitions.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "msgs/runtime/config.h"
#include "retarget/mujoco_model.h"
#include "sim/frame_input.h"
#include "sim/motion_file.h"
#include "sim/sim_robot.h"
#include "sim/sim_settings.h"
#include "sim/validation.h"

namespace kinema::sim::testing {

inline std::string G1Mjcf() {
  return std::string(KINEMA_SHARED_DIR) + "/robots/unitree_g1/g1_mj222.xml";
}
inline std::string G1Scene() {
  return std::string(KINEMA_SHARED_DIR) + "/robots/unitree_g1/scene_mj222.xml";
}
inline std::string G1Config() {
  return std::string(KINEMA_SOURCE_DIR) + "/assets/robots/unitree_g1/sim.yaml";
}

// RobotModel::Load, through a cache of compiled models: compiling the G1's meshes takes most
// of a second, reading the compiled model back a tenth of that (and gives the same model and
// hash). The cache lives in /tmp, keyed by the file's path, size and modification time, and
// is written atomically, so concurrent tests share it safely.
inline retarget::RobotModel CachedRobotModel(const std::string& mjcf) {
  struct stat st;
  if (stat(mjcf.c_str(), &st) != 0) return retarget::RobotModel::Load(mjcf);  // its error
  uint64_t key = 1469598103934665603ull;
  const std::string id = mjcf + "|" + std::to_string(st.st_size) + "|" +
                         std::to_string(st.st_mtim.tv_sec) + "." +
                         std::to_string(st.st_mtim.tv_nsec) + "|" + mj_versionString();
  for (unsigned char c : id) key = (key ^ c) * 1099511628211ull;
  const std::string dir = "/tmp/kinema-test-models";
  char name[32];
  std::snprintf(name, sizeof(name), "/%016llx.mjb", static_cast<unsigned long long>(key));
  const std::string cached = dir + name;
  if (access(cached.c_str(), R_OK) == 0) {
    if (mjModel* m = mj_loadModel(cached.c_str(), nullptr)) {
      return retarget::RobotModel::FromModel(retarget::UniqueMjModel(m), mjcf);
    }
  }
  retarget::RobotModel model = retarget::RobotModel::Load(mjcf);
  mkdir(dir.c_str(), 0777);
  const std::string temporary = cached + "." + std::to_string(getpid());
  mj_saveModel(&model.model(), temporary.c_str(), nullptr, 0);
  std::rename(temporary.c_str(), cached.c_str());
  return model;
}

// The committed G1 config with the shared robot files; `overrides` as with --set.
inline SimSettings G1Settings(const std::vector<std::string>& overrides = {}) {
  SimSettings s = LoadSimSettings(msgs::Config::Load(G1Config(), overrides));
  s.robot.mjcf = G1Mjcf();
  s.robot.scene = G1Scene();
  return s;
}

// The G1 as SimRobot::Load makes it (with the model cache above).
inline SimRobot LoadG1(const std::vector<std::string>& overrides = {}) {
  const SimSettings settings = G1Settings(overrides);
  return SimRobot::Make(CachedRobotModel(settings.robot.mjcf),
                        CachedRobotModel(settings.robot.scene), settings);
}

inline int JointIndex(const SimRobot& robot, const std::string& name) {
  for (size_t i = 0; i < robot.joints().size(); ++i) {
    if (robot.joints()[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

// The model's first keyframe (the G1's "stand") as a frame at time t.
inline MotionFrame StandFrame(const SimRobot& robot, double t = 0.0) {
  const mjModel& m = robot.model();
  const double* q = m.nkey > 0 ? m.key_qpos : m.qpos0;
  MotionFrame f;
  f.time_s = t;
  const int root = robot.root_qpos();
  for (int k = 0; k < 3; ++k) f.root_position[k] = q[root + k];
  for (int k = 0; k < 4; ++k) f.root_quaternion[k] = q[root + 3 + k];
  for (const SimJoint& j : robot.joints()) f.joints.push_back(q[j.qpos]);
  return f;
}

inline std::vector<MotionFrame> StandMotion(const SimRobot& robot, double seconds,
                                            double fps = 30) {
  std::vector<MotionFrame> frames;
  for (int i = 0; i <= static_cast<int>(std::lround(seconds * fps)); ++i) {
    frames.push_back(StandFrame(robot, i / fps));
  }
  return frames;
}

// Mean world position of the foot bodies for a frame.
inline void FeetPosition(const SimRobot& robot, const MotionFrame& f, double out[3]) {
  retarget::UniqueMjData d = retarget::MakeData(robot.model());
  FrameConverter converter(robot);
  converter.ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                   f.joints.size(), d->qpos);
  mj_kinematics(&robot.model(), d.get());
  for (int k = 0; k < 3; ++k) out[k] = 0.0;
  for (int b : robot.feet()) {
    for (int k = 0; k < 3; ++k) out[k] += d->xpos[3 * b + k] / robot.feet().size();
  }
}

// Moves the root so that the feet are where they are when standing (feet planted).
inline void PlantFeet(const SimRobot& robot, MotionFrame* f) {
  double stand[3], now[3];
  FeetPosition(robot, StandFrame(robot), stand);
  FeetPosition(robot, *f, now);
  for (int k = 0; k < 3; ++k) f->root_position[k] += stand[k] - now[k];
}

inline double Ease(double t, double t0, double t1) {  // 0 before t0, 1 after t1, smooth between
  if (t <= t0) return 0.0;
  if (t >= t1) return 1.0;
  return 0.5 - 0.5 * std::cos(M_PI * (t - t0) / (t1 - t0));
}

// About 8 s: stand; squat (hips, knees, ankles, feet planted); raise the arms; stand up while
// the right arm waves; twist the torso; back to standing. Plausible for the G1. Throws
// std::invalid_argument for a robot without one of the G1 joint names it moves.
inline std::vector<MotionFrame> SquatWaveMotion(const SimRobot& robot, double fps = 30) {
  const auto j = [&](const char* name) {
    const int index = JointIndex(robot, name);
    if (index < 0) {
      throw std::invalid_argument(std::string("SquatWaveMotion: the robot has no joint ") + name);
    }
    return index;
  };
  std::vector<MotionFrame> frames;
  const double seconds = 8.0;
  for (int i = 0; i <= static_cast<int>(seconds * fps); ++i) {
    const double t = i / fps;
    MotionFrame f = StandFrame(robot, t);
    const double squat = 0.55 * (Ease(t, 0.8, 2.6) - Ease(t, 4.2, 5.8));
    for (const char* side : {"left", "right"}) {
      const std::string s = side;
      f.joints[j((s + "_hip_pitch_joint").c_str())] = -squat;
      f.joints[j((s + "_knee_joint").c_str())] = 2.0 * squat;
      f.joints[j((s + "_ankle_pitch_joint").c_str())] = -squat;
    }
    const double arms = Ease(t, 2.2, 3.6) - Ease(t, 6.4, 7.6);
    f.joints[j("left_shoulder_pitch_joint")] = -0.9 * arms;
    f.joints[j("left_elbow_joint")] = 0.5 * arms;
    const double wave_up = Ease(t, 3.6, 4.4) - Ease(t, 6.4, 7.4);
    f.joints[j("right_shoulder_pitch_joint")] = -0.9 * arms - 0.6 * wave_up;
    f.joints[j("right_shoulder_roll_joint")] = -1.1 * wave_up;
    f.joints[j("right_elbow_joint")] =
        0.5 * arms + wave_up * (0.75 + 0.45 * std::sin(2 * M_PI * 1.4 * (t - 3.6)));
    f.joints[j("waist_yaw_joint")] =
        0.35 * std::sin(2 * M_PI * 0.5 * (t - 5.8)) * (Ease(t, 5.8, 6.2) - Ease(t, 7.4, 7.9));
    PlantFeet(robot, &f);
    frames.push_back(f);
  }
  return frames;
}

// Standing, with the root lowered by `depth` between t0 and t1 (feet into the floor).
inline std::vector<MotionFrame> SunkMotion(const SimRobot& robot, double depth) {
  std::vector<MotionFrame> frames = StandMotion(robot, 2.0);
  for (MotionFrame& f : frames) {
    if (f.time_s >= 0.5 && f.time_s <= 1.5) f.root_position[2] -= depth;
  }
  return frames;
}

// Standing, with `joint` driven smoothly to `past` rad beyond its upper limit and back.
inline std::vector<MotionFrame> PastLimitMotion(const SimRobot& robot, const std::string& joint,
                                                double past) {
  const int index = JointIndex(robot, joint);
  const SimJoint& jt = robot.joints()[index];
  std::vector<MotionFrame> frames = StandMotion(robot, 3.0);
  for (MotionFrame& f : frames) {
    const double s = Ease(f.time_s, 0.5, 1.5) - Ease(f.time_s, 1.5, 2.5);
    f.joints[index] = (1 - s) * f.joints[index] + s * (jt.upper + past);
  }
  return frames;
}

// The pelvis held at standing height while the legs fold up under it: nothing carries the
// robot, so the free physics must fall (and the assistance must carry its whole weight).
inline std::vector<MotionFrame> FloatingMotion(const SimRobot& robot) {
  const auto j = [&](const std::string& name) { return JointIndex(robot, name); };
  std::vector<MotionFrame> frames = StandMotion(robot, 3.0);
  for (MotionFrame& f : frames) {
    const double s = Ease(f.time_s, 0.2, 0.8);
    for (const std::string side : {"left", "right"}) {
      f.joints[j(side + "_hip_pitch_joint")] = -1.6 * s;
      f.joints[j(side + "_knee_joint")] = 2.4 * s;
    }
    f.root_position[2] += 0.05 * s;
  }
  return frames;
}

inline std::vector<std::string> JointNames(const SimRobot& robot) {
  std::vector<std::string> names;
  for (const SimJoint& j : robot.joints()) names.push_back(j.name);
  return names;
}

// A motion frame as a wire frame (index `index` of stream `stream`).
inline msgs::RobotFrame ToRobotFrame(const SimRobot& robot, const MotionFrame& f, uint64_t index,
                                     const std::string& stream = "test") {
  msgs::RobotFrame r;
  r.stream = stream;
  r.seq = index;
  r.frame = index;
  for (int k = 0; k < 3; ++k) r.root_position[k] = static_cast<float>(f.root_position[k]);
  for (int k = 0; k < 4; ++k) r.root_orientation[k] = static_cast<float>(f.root_quaternion[k]);
  for (double v : f.joints) r.joint_positions.push_back(static_cast<float>(v));
  r.joint_velocities.assign(f.joints.size(), 0.0f);
  r.model_hash = robot.robot().hash();
  return r;
}

// Validates frames (with their own times) and returns the result.
inline ValidationResult ValidateFrames(const SimRobot& robot,
                                       const std::vector<MotionFrame>& frames,
                                       Validation::Mode mode = Validation::Mode::kDeferred,
                                       int threads = 2) {
  Validation v(robot, "test", mode);
  for (const MotionFrame& f : frames) {
    v.AddTimed(f.time_s, f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
               f.joints.size(), 0.0);
  }
  v.Run(threads);
  return v.Result();
}

}  // namespace kinema::sim::testing
