#include "sim/validation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/report/report.h"
#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

using testing::ValidateFrames;

class ValidationTest : public ::testing::Test {
 protected:
  ValidationTest() : robot_(testing::LoadG1()) {}

  Verdict JudgeFrames(const std::vector<MotionFrame>& frames) {
    return Judge(ValidateFrames(robot_, frames), robot_.settings().checks);
  }
  static const CheckResult& Check(const Verdict& v, const std::string& name) {
    for (const CheckResult& c : v.checks) {
      if (c.name == name) return c;
    }
    throw std::runtime_error("no check " + name);
  }
  // Equal maps, NaN values included (a metric without data is NaN in every run).
  static void ExpectSameMetrics(const std::map<std::string, double>& a,
                                const std::map<std::string, double>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (const auto& [name, value] : a) {
      ASSERT_EQ(b.count(name), 1u) << name;
      const double other = b.at(name);
      EXPECT_TRUE(value == other || (std::isnan(value) && std::isnan(other)))
          << name << ": " << value << " vs " << other;
    }
  }
  static std::vector<std::string> Failed(const Verdict& v) {
    std::vector<std::string> names;
    for (const CheckResult& c : v.checks) {
      if (!c.passed) names.push_back(c.name);
    }
    return names;
  }

  SimRobot robot_;
};

TEST_F(ValidationTest, AStandingPoseValidatesClean) {
  const Verdict v = JudgeFrames(testing::StandMotion(robot_, 2.0));
  EXPECT_TRUE(v.passed) << ::testing::PrintToString(Failed(v));
  EXPECT_EQ(v.checks.size(), 18u);
  EXPECT_EQ(v.metrics.at("frames"), 61);
}

TEST_F(ValidationTest, AFootPushedFiveCentimetresIntoTheFloorIsFlagged) {
  const Verdict v = JudgeFrames(testing::SunkMotion(robot_, 0.05));
  EXPECT_FALSE(v.passed);
  const CheckResult& c = Check(v, "penetration");
  EXPECT_FALSE(c.passed);
  EXPECT_NEAR(c.value, 0.05, 0.003);
}

TEST_F(ValidationTest, AJointDrivenPastItsLimitIsFlagged) {
  const Verdict v = JudgeFrames(testing::PastLimitMotion(robot_, "left_knee_joint", 0.2));
  EXPECT_FALSE(v.passed);
  const CheckResult& c = Check(v, "joint_limits");
  EXPECT_FALSE(c.passed);
  EXPECT_NEAR(c.value, -0.2, 1e-6);
  EXPECT_TRUE(Check(v, "joint_speed").passed);  // the motion itself is slow
}

TEST_F(ValidationTest, AMotionThatMustFallIsDetectedAsFalling) {
  const ValidationResult r = ValidateFrames(robot_, testing::FloatingMotion(robot_));
  const Verdict v = Judge(r, robot_.settings().checks);
  EXPECT_FALSE(Check(v, "no_fall").passed);
  EXPECT_FALSE(Check(v, "assistance").passed);
  ASSERT_TRUE(r.free);
  EXPECT_GT(r.free->first_fall_time_s, 0.2);
  EXPECT_LT(r.free->first_fall_time_s, 1.5);
  EXPECT_GT(v.metrics.at("physics_first_fall_time_s"), 0.2);
}

TEST_F(ValidationTest, TheSameInputGivesIdenticalMetricsEveryWayItRuns) {
  std::vector<MotionFrame> frames = testing::SquatWaveMotion(robot_);
  frames.resize(120);  // the squat, 4 s
  const CheckThresholds& t = robot_.settings().checks;
  const Verdict deferred2 =
      Judge(ValidateFrames(robot_, frames, Validation::Mode::kDeferred, 2), t);
  const Verdict deferred1 =
      Judge(ValidateFrames(robot_, frames, Validation::Mode::kDeferred, 1), t);
  const Verdict again = Judge(ValidateFrames(robot_, frames, Validation::Mode::kDeferred, 2), t);
  const Verdict immediate = Judge(ValidateFrames(robot_, frames, Validation::Mode::kImmediate), t);
  EXPECT_TRUE(deferred2.passed) << ::testing::PrintToString(Failed(deferred2));
  ExpectSameMetrics(deferred2.metrics, deferred1.metrics);
  ExpectSameMetrics(deferred2.metrics, again.metrics);
  ExpectSameMetrics(deferred2.metrics, immediate.metrics);
}

TEST_F(ValidationTest, BadFramesAreCountedAndFailTheVerdict) {
  Validation v(robot_, "bad", Validation::Mode::kImmediate);
  const std::vector<MotionFrame> frames = testing::StandMotion(robot_, 1.0);
  for (size_t i = 0; i < frames.size(); ++i) {
    msgs::RobotFrame f = testing::ToRobotFrame(robot_, frames[i], i);
    if (i == 3) f.model_hash = "0000000000000000";  // another robot
    if (i == 4) f.joint_positions.resize(12);       // wrong joint count
    if (i == 5) f.joint_positions[0] = NAN;         // NaN
    if (i == 6) f.root_orientation = {2, 0, 0, 0};  // not a rotation
    if (i >= 10 && i < 13) continue;                // lost
    EXPECT_EQ(v.Add(f).has_value(), i >= 3 && i <= 6) << i;
  }
  msgs::RobotFrame old = testing::ToRobotFrame(robot_, frames[0], 2);
  EXPECT_EQ(v.Add(old), Rejection::kOutOfOrder);
  const ValidationResult r = v.Result();
  EXPECT_EQ(r.input.hash_mismatch, 1u);
  EXPECT_EQ(r.input.joint_count, 1u);
  EXPECT_EQ(r.input.non_finite, 1u);
  EXPECT_EQ(r.input.bad_quaternion, 1u);
  EXPECT_EQ(r.input.out_of_order, 1u);
  // Frames 3-6 were rejected (counted once, as rejected), 10-12 never came.
  EXPECT_EQ(r.input.missing, 3u);
  EXPECT_EQ(r.input.accepted, 31u - 4u - 3u);
  const Verdict verdict = Judge(r, robot_.settings().checks);
  EXPECT_FALSE(verdict.passed);
  EXPECT_FALSE(Check(verdict, "input_valid").passed);
  EXPECT_EQ(verdict.metrics.at("input_frames_rejected"), 5);
  EXPECT_FALSE(Check(verdict, "input_complete").passed);  // 3 of 27 lost
  EXPECT_TRUE(Check(verdict, "penetration").passed);      // the rest is still judged
}

TEST_F(ValidationTest, FramesForAnotherRobotAloneNeverPass) {
  Validation v(robot_, "other", Validation::Mode::kDeferred);
  for (size_t i = 0; i < 10; ++i) {
    msgs::RobotFrame f = testing::ToRobotFrame(robot_, testing::StandFrame(robot_), i);
    f.model_hash = "ffffffffffffffff";
    v.Add(f);
  }
  v.Run(2);
  const Verdict verdict = Judge(v.Result(), robot_.settings().checks);
  EXPECT_FALSE(verdict.passed);
  EXPECT_FALSE(Check(verdict, "has_frames").passed);
  EXPECT_EQ(verdict.checks.size(), 3u);  // nothing else can be judged
}

TEST_F(ValidationTest, FrameTimesComeFromIndicesAndTheConfiguredRate) {
  Validation v(robot_, "t", Validation::Mode::kImmediate);
  const MotionFrame stand = testing::StandFrame(robot_);
  v.Add(testing::ToRobotFrame(robot_, stand, 100));
  v.Add(testing::ToRobotFrame(robot_, stand, 160));
  EXPECT_DOUBLE_EQ(v.last_time(), 2.0);
  EXPECT_EQ(v.Result().input.missing, 59u);
}

}  // namespace
}  // namespace kinema::sim
