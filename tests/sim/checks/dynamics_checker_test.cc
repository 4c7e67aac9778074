#include "sim/checks/dynamics_checker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/report/report.h"
#include "tests/sim/allocation_counter.h"
#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

constexpr double kGravity = 9.81;

struct Checked {
  DynamicsSummary summary;
  std::vector<DynamicsFrameMetrics> frames;  // the judged ones
  std::vector<std::array<double, 3>> com;    // [every frame] centre of mass, world
  std::vector<size_t> judged_after;          // frame index whose arrival judged frames[k]
};

Checked Check(const SimRobot& robot, const std::vector<MotionFrame>& frames) {
  DynamicsChecker checker(robot);
  FrameConverter converter(robot);
  retarget::UniqueMjData d = retarget::MakeData(robot.model());
  std::vector<double> qpos(robot.nq());
  Checked run;
  for (size_t i = 0; i < frames.size(); ++i) {
    const MotionFrame& f = frames[i];
    converter.ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                     f.joints.size(), qpos.data());
    std::copy(qpos.begin(), qpos.end(), d->qpos);
    mj_kinematics(&robot.model(), d.get());
    mj_comPos(&robot.model(), d.get());
    const double* c = d->subtree_com + 3 * robot.root_body();
    run.com.push_back({c[0], c[1], c[2]});
    FrameSample s;
    s.index = i;
    s.time_s = f.time_s;
    s.qpos = qpos.data();
    DynamicsFrameMetrics m;
    if (checker.Process(s, &m)) {
      run.frames.push_back(m);
      run.judged_after.push_back(i);
    }
  }
  run.summary = checker.summary();
  return run;
}

// A rotation about the vertical axis by `yaw`, applied to the whole robot about the origin,
// then a shift: the same pose elsewhere on the floor.
void YawAndShift(MotionFrame* f, double yaw, double dx, double dy) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double x = f->root_position[0], y = f->root_position[1];
  f->root_position[0] = c * x - s * y + dx;
  f->root_position[1] = s * x + c * y + dy;
  const double qw = std::cos(yaw / 2), qz = std::sin(yaw / 2);
  const std::array<double, 4> q = f->root_quaternion;
  f->root_quaternion = {qw * q[0] - qz * q[3], qw * q[1] - qz * q[2], qw * q[2] + qz * q[1],
                        qw * q[3] + qz * q[0]};
}

class DynamicsCheckerTest : public ::testing::Test {
 protected:
  DynamicsCheckerTest() : robot_(testing::LoadG1()) {}
  SimRobot robot_;
};

TEST_F(DynamicsCheckerTest, StandingNeedsItsWeightWithTheZmpUnderTheCentreOfMass) {
  for (const double yaw : {0.0, M_PI / 2, 2.5}) {
    std::vector<MotionFrame> frames = testing::StandMotion(robot_, 1.0);
    for (MotionFrame& f : frames) YawAndShift(&f, yaw, 1.5, -2.0);
    const Checked run = Check(robot_, frames);
    ASSERT_EQ(run.frames.size(), frames.size() - 6) << "5-frame window: the first and last 3";
    for (size_t k = 0; k < run.frames.size(); ++k) {
      const DynamicsFrameMetrics& m = run.frames[k];
      const std::array<double, 3>& com = run.com[run.judged_after[k] - 3];
      EXPECT_TRUE(m.supported);
      EXPECT_NEAR(m.force_ratio, 1.0, 1e-9);
      EXPECT_NEAR(m.unsupported_ratio, 0.0, 1e-12);
      EXPECT_NEAR(m.zmp[0], com[0], 1e-9) << "yaw " << yaw;
      EXPECT_NEAR(m.zmp[1], com[1], 1e-9) << "yaw " << yaw;
      EXPECT_EQ(m.zmp_outside_m, 0.0) << "the centre of mass is above the feet";
    }
    EXPECT_EQ(run.summary.frames, run.frames.size());
    EXPECT_EQ(run.summary.supported_frames, run.frames.size());
    EXPECT_EQ(run.summary.zmp_outside_frames, 0u);
  }
}

TEST_F(DynamicsCheckerTest, FramesAreJudgedWithTheLagOfHalfTheWindowPlusOne) {
  const std::vector<MotionFrame> frames = testing::StandMotion(robot_, 0.5);
  const Checked run = Check(robot_, frames);
  ASSERT_FALSE(run.frames.empty());
  EXPECT_EQ(run.judged_after[0], 6u) << "frame 3's window (frames 1-5) needs frame 6";
  EXPECT_DOUBLE_EQ(run.frames[0].time_s, frames[3].time_s);
}

// The whole standing robot carried forward with constant acceleration a: a rigid translation,
// so the required force is m (a, 0, g) exactly (finite differences of a parabola are exact)
// and the zero-moment point lies c_z a / g behind the centre of mass.
TEST_F(DynamicsCheckerTest, AcceleratingForwardMovesTheZmpBehindTheCentreOfMass) {
  const double a = 4.0;
  std::vector<MotionFrame> frames = testing::StandMotion(robot_, 1.0);
  for (MotionFrame& f : frames) f.root_position[0] += 0.5 * a * f.time_s * f.time_s;
  const Checked run = Check(robot_, frames);
  ASSERT_FALSE(run.frames.empty());
  for (size_t k = 0; k < run.frames.size(); ++k) {
    const DynamicsFrameMetrics& m = run.frames[k];
    // The required wrench is averaged over the 5 frames around the judged one; the force is
    // the same in all, so the moment's mean is that of the centre of mass's positions.
    std::array<double, 3> com{0, 0, 0};
    for (size_t j = run.judged_after[k] - 5; j < run.judged_after[k]; ++j) {
      for (int axis = 0; axis < 3; ++axis) com[axis] += run.com[j][axis] / 5;
    }
    EXPECT_NEAR(m.force_ratio, std::hypot(a, kGravity) / kGravity, 1e-6);
    EXPECT_NEAR(m.unsupported_ratio, 0.0, 1e-12) << "a / g = 0.41 is inside the friction cone";
    EXPECT_NEAR(m.zmp[0], com[0] - com[2] * a / kGravity, 1e-6);
    EXPECT_NEAR(m.zmp[1], com[1], 1e-6);
    EXPECT_GT(m.zmp_outside_m, 0.1) << "about 0.27 m behind the centre of mass: behind the heels";
  }
  EXPECT_EQ(run.summary.zmp_outside_frames, run.summary.supported_frames);
  EXPECT_DOUBLE_EQ(run.summary.zmp_outside_fraction, 1.0);
}

TEST_F(DynamicsCheckerTest, AccelerationBeyondFrictionIsUnsupportedByItsDistanceToTheCone) {
  const double a = 10.0, mu = robot_.settings().dynamics.friction_coefficient;
  std::vector<MotionFrame> frames = testing::StandMotion(robot_, 1.0);
  for (MotionFrame& f : frames) f.root_position[1] += 0.5 * a * f.time_s * f.time_s;
  const Checked run = Check(robot_, frames);
  ASSERT_FALSE(run.frames.empty());
  const double expected = (a - mu * kGravity) / std::sqrt(1 + mu * mu) / kGravity;
  for (const DynamicsFrameMetrics& m : run.frames) EXPECT_NEAR(m.unsupported_ratio, expected, 1e-6);
  EXPECT_NEAR(run.summary.unsupported_mean_ratio, expected, 1e-6);
}

TEST_F(DynamicsCheckerTest, BallisticFlightNeedsNoForceAndHoveringNeedsTheWholeWeight) {
  std::vector<MotionFrame> flight = testing::StandMotion(robot_, 0.6);
  for (MotionFrame& f : flight) {
    const double t = f.time_s;
    f.root_position[0] += 1.2 * t;
    f.root_position[2] += 0.3 + 3.0 * t - 0.5 * kGravity * t * t;
  }
  const Checked up = Check(robot_, flight);
  ASSERT_FALSE(up.frames.empty());
  for (const DynamicsFrameMetrics& m : up.frames) {
    EXPECT_FALSE(m.supported);
    EXPECT_NEAR(m.force_ratio, 0.0, 1e-6);
    EXPECT_NEAR(m.unsupported_ratio, 0.0, 1e-6);
    EXPECT_TRUE(std::isnan(m.zmp[0]));
  }
  EXPECT_EQ(up.summary.flight_frames, up.frames.size());
  EXPECT_EQ(up.summary.supported_frames, 0u);
  EXPECT_EQ(up.summary.zmp_outside_fraction, 0.0);

  std::vector<MotionFrame> hover = testing::StandMotion(robot_, 0.6);
  for (MotionFrame& f : hover) f.root_position[2] += 0.3;
  const Checked held = Check(robot_, hover);
  ASSERT_FALSE(held.frames.empty());
  for (const DynamicsFrameMetrics& m : held.frames) EXPECT_NEAR(m.unsupported_ratio, 1.0, 1e-9);
}

TEST_F(DynamicsCheckerTest, TheVerdictFailsAFloatingMotionAndPassesAPlantedSquat) {
  const CheckThresholds& t = robot_.settings().checks;
  const auto check = [](const Verdict& v, const std::string& name) {
    for (const CheckResult& c : v.checks) {
      if (c.name == name) return c;
    }
    ADD_FAILURE() << "no check " << name;
    return CheckResult{};
  };
  const Verdict floating =
      Judge(testing::ValidateFrames(robot_, testing::FloatingMotion(robot_)), t);
  EXPECT_FALSE(check(floating, "support_force").passed);
  EXPECT_GT(floating.metrics.at("dynamics_unsupported_force_mean_ratio"), 0.5);
  EXPECT_FALSE(floating.passed);

  const Verdict squat = Judge(testing::ValidateFrames(robot_, testing::SquatWaveMotion(robot_)), t);
  EXPECT_TRUE(check(squat, "support_force").passed);
  EXPECT_TRUE(check(squat, "zmp").passed);
  EXPECT_LT(squat.metrics.at("dynamics_zmp_outside_fraction"), 0.05);
  EXPECT_NEAR(squat.metrics.at("dynamics_force_mean_ratio"), 1.0, 0.05);
}

TEST_F(DynamicsCheckerTest, TooShortAStreamFailsTheChecksInsteadOfPassingThem) {
  const Verdict v = Judge(testing::ValidateFrames(robot_, testing::StandMotion(robot_, 0.1)),
                          robot_.settings().checks);
  EXPECT_EQ(v.metrics.at("dynamics_frames"), 0.0);
  for (const CheckResult& c : v.checks) {
    if (c.name == "support_force" || c.name == "zmp") {
      EXPECT_FALSE(c.passed) << c.name;
    }
  }
}

TEST_F(DynamicsCheckerTest, DisabledItMakesNoChecks) {
  const SimRobot robot = testing::LoadG1({"dynamics.enabled=false"});
  const ValidationResult r = testing::ValidateFrames(robot, testing::StandMotion(robot, 1.0));
  EXPECT_FALSE(r.dynamics);
  const Verdict v = Judge(r, robot.settings().checks);
  for (const CheckResult& c : v.checks) EXPECT_NE(c.name, "zmp");
}

TEST_F(DynamicsCheckerTest, ProcessAllocatesNothing) {
  std::vector<MotionFrame> frames = testing::SquatWaveMotion(robot_);
  DynamicsChecker checker(robot_);
  FrameConverter converter(robot_);
  std::vector<std::vector<double>> states(frames.size(), std::vector<double>(robot_.nq()));
  for (size_t i = 0; i < frames.size(); ++i) {
    const MotionFrame& f = frames[i];
    converter.ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                     f.joints.size(), states[i].data());
  }
  const long before = kinema::testing::allocations;
  int judged = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    FrameSample s;
    s.index = i;
    s.time_s = frames[i].time_s;
    s.qpos = states[i].data();
    judged += checker.Process(s, nullptr) ? 1 : 0;
  }
  EXPECT_EQ(kinema::testing::allocations - before, 0);
  EXPECT_EQ(judged, static_cast<int>(frames.size()) - 6);
}

}  // namespace
}  // namespace kinema::sim
