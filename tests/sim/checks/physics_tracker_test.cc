#include "sim/checks/physics_tracker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/sim/allocation_counter.h"
#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

struct Tracked {
  TrackingSummary summary;
  std::vector<TrackingFrameMetrics> frames;
  MetricSeries series{{{"x"}}};
};

Tracked Track(const SimRobot& robot, TrackingMode mode, const std::vector<MotionFrame>& frames) {
  PhysicsTracker tracker(robot, mode, 1, 16);
  FrameConverter converter(robot);
  std::vector<double> qpos(robot.nq());
  Tracked run;
  for (size_t i = 0; i < frames.size(); ++i) {
    const MotionFrame& f = frames[i];
    converter.ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                     f.joints.size(), qpos.data());
    FrameSample s;
    s.index = i;
    s.time_s = f.time_s;
    s.qpos = qpos.data();
    TrackingFrameMetrics m;
    tracker.Process(s, &m);
    run.frames.push_back(m);
  }
  run.summary = tracker.summary();
  run.series = tracker.series();
  return run;
}

class PhysicsTrackerTest : public ::testing::Test {
 protected:
  PhysicsTrackerTest() : robot_(testing::LoadG1()) {}
  SimRobot robot_;
};

TEST_F(PhysicsTrackerTest, StandingStaysUpWithSmallErrorsAndNoAssistance) {
  const std::vector<MotionFrame> frames = testing::StandMotion(robot_, 2.0);
  const Tracked free_run = Track(robot_, TrackingMode::kFree, frames);
  EXPECT_EQ(free_run.summary.falls, 0u);
  EXPECT_TRUE(std::isnan(free_run.summary.first_fall_time_s));
  EXPECT_LT(free_run.summary.joint_rms_max_rad, 0.02);
  EXPECT_NEAR(free_run.frames.back().root_height_m, 0.79, 0.01);  // README: rests at 0.790-0.7916
  EXPECT_LT(free_run.summary.torque_ratio_max, 0.5);
  EXPECT_EQ(free_run.summary.saturated_frames, 0u);
  EXPECT_EQ(free_run.summary.instabilities, 0u);
  // 2 s at 2 ms per step, 30 frames per second: 1000 steps in all.
  EXPECT_EQ(free_run.summary.steps, 1000u);
  const Tracked assisted = Track(robot_, TrackingMode::kAssisted, frames);
  EXPECT_LT(assisted.summary.assist_force_mean_ratio, 0.05);
  EXPECT_EQ(assisted.summary.falls, 0u);
}

TEST_F(PhysicsTrackerTest, AFloatingMotionFallsAndNeedsItsWeightInAssistance) {
  const std::vector<MotionFrame> frames = testing::FloatingMotion(robot_);
  const Tracked free_run = Track(robot_, TrackingMode::kFree, frames);
  EXPECT_GE(free_run.summary.falls, 1u);
  EXPECT_GT(free_run.summary.first_fall_time_s, 0.2);
  EXPECT_LT(free_run.summary.first_fall_time_s, 1.5);
  ASSERT_FALSE(free_run.summary.fall_times_s.empty());
  EXPECT_EQ(free_run.summary.fall_times_s[0], free_run.summary.first_fall_time_s);
  // Held by the assistance alone once the legs are folded: the force is the robot's weight.
  const Tracked assisted = Track(robot_, TrackingMode::kAssisted, frames);
  const int c = assisted.series.Find("assist_force_ratio");
  const double last = assisted.series.Values(c).back();
  EXPECT_NEAR(last, 1.0, 0.1);
  EXPECT_EQ(assisted.summary.falls, 0u);
}

TEST_F(PhysicsTrackerTest, TheSameInputGivesIdenticalResults) {
  std::vector<MotionFrame> frames = testing::SquatWaveMotion(robot_);
  frames.resize(90);
  const Tracked a = Track(robot_, TrackingMode::kFree, frames);
  const Tracked b = Track(robot_, TrackingMode::kFree, frames);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].joint_rms_error_rad, b.frames[i].joint_rms_error_rad) << i;
    EXPECT_EQ(a.frames[i].torque_ratio_max, b.frames[i].torque_ratio_max) << i;
    EXPECT_EQ(a.frames[i].root_height_m, b.frames[i].root_height_m) << i;
  }
  EXPECT_EQ(a.summary.joint_rms_mean_rad, b.summary.joint_rms_mean_rad);
}

TEST_F(PhysicsTrackerTest, TheSquatIsTrackedWithoutFalling) {
  const Tracked free_run = Track(robot_, TrackingMode::kFree, testing::SquatWaveMotion(robot_));
  EXPECT_EQ(free_run.summary.falls, 0u);
  EXPECT_LT(free_run.summary.joint_rms_mean_rad, 0.05);
  EXPECT_LT(free_run.summary.saturation_fraction, 0.05);
}

TEST_F(PhysicsTrackerTest, ProcessAllocatesNothing) {
  PhysicsTracker tracker(robot_, TrackingMode::kAssisted, 1, 16);
  const std::vector<MotionFrame> frames = testing::StandMotion(robot_, 0.5);
  FrameConverter converter(robot_);
  std::vector<double> qpos(robot_.nq());
  const MotionFrame& f = frames[0];
  converter.ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                   f.joints.size(), qpos.data());
  const long before = kinema::testing::allocations;
  for (size_t i = 0; i < frames.size(); ++i) {
    FrameSample s;
    s.index = i;
    s.time_s = frames[i].time_s;
    s.qpos = qpos.data();
    tracker.Process(s, nullptr);
  }
  EXPECT_EQ(kinema::testing::allocations - before, 0);
}

// A robot with motors and an unactuated joint, tracked by the PD loop with the root held.
TEST(PhysicsTrackerPdTest, PdGainsTrackAJointMotion) {
  const char mjcf[] = R"(
<mujoco model="arm">
  <compiler angle="radian" autolimits="true"/>
  <worldbody>
    <geom type="plane" size="5 5 0.1"/>
    <body name="base" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.1 0.1 0.1" mass="5"/>
      <body name="link" pos="0 0 -0.1">
        <joint name="shoulder" axis="0 1 0" range="-2 2"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
        <body name="tip" pos="0.3 0 0">
          <joint name="elbow" axis="0 1 0" range="-2 2"/>
          <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="0.5"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="shoulder" gear="10" ctrlrange="-5 5" ctrllimited="true"/></actuator>
</mujoco>)";
  const retarget::RobotModel model = retarget::RobotModel::FromString(mjcf, "arm.xml");
  const SimSettings settings = LoadSimSettings(msgs::Config::Parse(
      "robot: {feet: [tip]}\nphysics: {pd_kp: 200, pd_kd: 5, free: false, assist_frequency_hz: 10,"
      " pd_gains: {elbow: [20, 0.2]}}",
      "arm.yaml"));
  const SimRobot robot = SimRobot::Make(model, model, settings);
  ASSERT_EQ(robot.joints()[0].drive, JointDrive::kMotor);
  ASSERT_EQ(robot.joints()[1].drive, JointDrive::kApplied);
  std::vector<MotionFrame> frames;
  for (int i = 0; i <= 60; ++i) {
    MotionFrame f;
    f.time_s = i / 30.0;
    f.root_position = {0, 0, 1};
    f.joints = {0.5 * std::sin(f.time_s * 3), 0.3 * std::sin(f.time_s * 2)};
    frames.push_back(f);
  }
  const Tracked run = Track(robot, TrackingMode::kAssisted, frames);
  EXPECT_EQ(run.summary.instabilities, 0u);
  EXPECT_LT(run.summary.joint_rms_mean_rad, 0.05);
  EXPECT_GT(run.summary.torque_ratio_max, 0.0);  // the motor's limit: 5 x 10 N·m
  EXPECT_LE(run.summary.torque_ratio_max, 1.0 + 1e-9);
}

}  // namespace
}  // namespace kinema::sim
