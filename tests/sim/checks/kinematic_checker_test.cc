#include "sim/checks/kinematic_checker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/sim/allocation_counter.h"
#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

using testing::JointIndex;
using testing::StandFrame;

class KinematicCheckerTest : public ::testing::Test {
 protected:
  KinematicCheckerTest()
      : robot_(testing::LoadG1({"physics.free=false", "physics.assisted=false"})) {}

  // Runs the frames through a checker; returns the per-frame metrics.
  std::vector<KinematicFrameMetrics> Run(const std::vector<MotionFrame>& frames,
                                         KinematicSummary* summary = nullptr) {
    KinematicChecker checker(robot_, 1, 16);
    FrameConverter converter(robot_);
    std::vector<double> qpos(robot_.nq());
    std::vector<KinematicFrameMetrics> out;
    for (size_t i = 0; i < frames.size(); ++i) {
      const MotionFrame& f = frames[i];
      EXPECT_FALSE(converter.ToQpos(f.root_position.data(), f.root_quaternion.data(),
                                    f.joints.data(), f.joints.size(), qpos.data()));
      FrameSample s;
      s.index = i;
      s.time_s = f.time_s;
      s.qpos = qpos.data();
      KinematicFrameMetrics m;
      checker.Process(s, &m);
      out.push_back(m);
    }
    if (summary) *summary = checker.summary();
    return out;
  }

  // The standing pose's penetration computed independently: the lowest foot sphere's bottom.
  double StandPenetration() {
    retarget::UniqueMjData d = retarget::MakeData(robot_.model());
    const MotionFrame f = StandFrame(robot_);
    FrameConverter(robot_).ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                                  f.joints.size(), d->qpos);
    mj_kinematics(&robot_.model(), d.get());
    double lowest = 1e9;
    for (int g = 0; g < robot_.model().ngeom; ++g) {
      if (robot_.model().geom_type[g] == mjGEOM_SPHERE && robot_.model().geom_contype[g]) {
        lowest = std::min(lowest, d->geom_xpos[3 * g + 2] - robot_.model().geom_size[3 * g]);
      }
    }
    return -lowest;
  }

  SimRobot robot_;
};

TEST_F(KinematicCheckerTest, StandingIsClean) {
  KinematicSummary s;
  const std::vector<KinematicFrameMetrics> m = Run(testing::StandMotion(robot_, 1.0), &s);
  EXPECT_NEAR(s.max_penetration_m, StandPenetration(), 1e-9);
  EXPECT_GT(s.max_penetration_m, 0.0);
  EXPECT_LT(s.max_penetration_m, 0.003);
  EXPECT_EQ(s.max_self_penetration_m, 0.0);
  EXPECT_EQ(s.max_body_speed_mps, 0.0);
  EXPECT_EQ(s.max_joint_speed_radps, 0.0);
  EXPECT_EQ(s.foot_slide_distance_m, 0.0);
  EXPECT_EQ(m.back().feet_in_contact, 2);
  EXPECT_NEAR(s.foot_contact_time_s, 2 * 1.0, 1e-9);  // two feet, 1 s
  EXPECT_GT(s.min_body_height_m, 0.0);
  EXPECT_EQ(s.frames_outside_limits, 0u);
  EXPECT_EQ(s.frames, 31u);
}

TEST_F(KinematicCheckerTest, AFootFiveCentimetresIntoTheFloorIsMeasured) {
  KinematicSummary s;
  Run(testing::SunkMotion(robot_, 0.05), &s);
  EXPECT_NEAR(s.max_penetration_m, 0.05 + StandPenetration(), 1e-6);
  EXPECT_NE(s.penetration_body.find("ankle_roll_link"), std::string::npos);
  int feet = 0;  // both feet are in (and the ankle-pitch links just above them)
  for (const auto& [body, depth] : s.body_penetration_m) {
    if (body.find("ankle_roll_link") != std::string::npos) {
      ++feet;
      EXPECT_NEAR(depth, 0.05 + StandPenetration(), 1e-6) << body;
    }
  }
  EXPECT_EQ(feet, 2);
}

TEST_F(KinematicCheckerTest, JointLimitMarginIsTheDistancePastTheLimit) {
  KinematicSummary s;
  Run(testing::PastLimitMotion(robot_, "left_knee_joint", 0.2), &s);
  EXPECT_NEAR(s.min_limit_margin_rad, -0.2, 1e-6);
  EXPECT_EQ(s.tightest_joint, "left_knee_joint");
  EXPECT_GT(s.frames_outside_limits, 0u);
}

TEST_F(KinematicCheckerTest, FiniteDifferenceSpeedAndAccelerationMatchTheMotion) {
  // Left elbow: q = q0 + 2 t (speed 2 rad/s) for the first second, then q = ... + 3 t^2 / 2
  // (acceleration 3 rad/s^2): second differences of a quadratic are exact.
  std::vector<MotionFrame> frames = testing::StandMotion(robot_, 2.0);
  const int elbow = JointIndex(robot_, "left_elbow_joint");
  std::vector<KinematicFrameMetrics> m;
  for (MotionFrame& f : frames) f.joints[elbow] = 0.1 + 2.0 * std::min(f.time_s, 1.0);
  m = Run(frames);
  EXPECT_NEAR(m[10].max_joint_speed_radps, 2.0, 1e-9);
  EXPECT_EQ(robot_.joints()[m[10].fastest_joint].name, "left_elbow_joint");
  EXPECT_NEAR(m[10].max_joint_accel_radps2, 0.0, 1e-9);
  EXPECT_NEAR(m[10].max_joint_speed_ratio, 2.0 / 40.0, 1e-9);
  for (MotionFrame& f : frames) f.joints[elbow] = 0.1 + 1.5 * f.time_s * f.time_s;
  m = Run(frames);
  EXPECT_NEAR(m[20].max_joint_accel_radps2, 3.0, 1e-7);
  EXPECT_EQ(m[0].max_joint_accel_radps2, 0.0);  // needs two previous frames
  EXPECT_EQ(m[1].max_joint_accel_radps2, 0.0);
}

TEST_F(KinematicCheckerTest, MissingFramesWidenTheIntervalInsteadOfInflatingSpeed) {
  std::vector<MotionFrame> frames = testing::StandMotion(robot_, 1.0);
  const int elbow = JointIndex(robot_, "left_elbow_joint");
  for (MotionFrame& f : frames) f.joints[elbow] = 0.1 + 2.0 * f.time_s;
  frames.erase(frames.begin() + 10, frames.begin() + 15);  // a gap of 5 frames
  const std::vector<KinematicFrameMetrics> m = Run(frames);
  EXPECT_NEAR(m[10].max_joint_speed_radps, 2.0, 1e-9);
}

TEST_F(KinematicCheckerTest, BodiesMovingTooFastOrBelowTheFloorAreCounted) {
  std::vector<MotionFrame> frames = testing::StandMotion(robot_, 1.0);
  for (MotionFrame& f : frames) f.root_position[0] = 20.0 * f.time_s;  // 20 m/s
  KinematicSummary s;
  Run(frames, &s);
  EXPECT_NEAR(s.max_body_speed_mps, 20.0, 1e-6);
  EXPECT_EQ(s.frames_body_too_fast, 30u);
  frames = testing::StandMotion(robot_, 0.5);
  for (MotionFrame& f : frames) f.root_position[2] -= 1.0;
  Run(frames, &s);
  EXPECT_LT(s.min_body_height_m, -0.05);
  EXPECT_EQ(s.frames_below_floor, frames.size());
}

TEST_F(KinematicCheckerTest, FeetSlidingWhileInContactIsMeasured) {
  std::vector<MotionFrame> frames = testing::StandMotion(robot_, 1.0);
  for (MotionFrame& f : frames) f.root_position[1] = 0.3 * f.time_s;  // skating sideways
  KinematicSummary s;
  Run(frames, &s);
  EXPECT_NEAR(s.foot_slide_max_mps, 0.3, 1e-6);
  EXPECT_NEAR(s.foot_slide_mean_mps, 0.3, 1e-6);
  EXPECT_NEAR(s.foot_slide_distance_m, 2 * 0.3, 1e-6);  // two feet, 1 s
  // Lifted feet do not slide.
  for (MotionFrame& f : frames) f.root_position[2] += 0.2;
  Run(frames, &s);
  EXPECT_EQ(s.foot_slide_distance_m, 0.0);
  EXPECT_EQ(s.foot_contact_time_s, 0.0);
}

TEST_F(KinematicCheckerTest, CrossedLegsAreASelfCollision) {
  std::vector<MotionFrame> frames = testing::StandMotion(robot_, 0.2);
  for (MotionFrame& f : frames) {
    f.joints[JointIndex(robot_, "left_hip_roll_joint")] = -0.5;
    f.joints[JointIndex(robot_, "right_hip_roll_joint")] = 0.5;
  }
  KinematicSummary s;
  Run(frames, &s);
  EXPECT_GT(s.max_self_penetration_m, 0.01);
  EXPECT_NE(s.self_collision_pair.find("left_"), std::string::npos) << s.self_collision_pair;
  EXPECT_NE(s.self_collision_pair.find("right_"), std::string::npos) << s.self_collision_pair;
}

TEST_F(KinematicCheckerTest, ProcessAllocatesNothing) {
  KinematicChecker checker(robot_, 1, 16);
  std::vector<MotionFrame> frames = testing::SquatWaveMotion(robot_);
  FrameConverter converter(robot_);
  std::vector<double> qpos(robot_.nq() * frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    const MotionFrame& f = frames[i];
    converter.ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                     f.joints.size(), &qpos[i * robot_.nq()]);
  }
  const long before = kinema::testing::allocations;
  for (size_t i = 0; i < frames.size(); ++i) {
    FrameSample s;
    s.index = i;
    s.time_s = frames[i].time_s;
    s.qpos = &qpos[i * robot_.nq()];
    checker.Process(s, nullptr);
  }
  EXPECT_EQ(kinema::testing::allocations - before, 0);
}

}  // namespace
}  // namespace kinema::sim
