// Bad input: frames with NaN/Inf, broken quaternions or absurd positions are rejected with a
// reason and change nothing; wild but valid frames never make the solver emit NaN, Inf or a
// joint outside its limits; misuse of the API is a clear error.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "retarget/ik/retarget.h"
#include "tests/retarget/fixtures.h"

namespace kinema::retarget {
namespace {

using testing::ClipFrames;
using testing::LoadRobot;

void ExpectSane(const RetargetModel& model, const msgs::RobotFrame& out) {
  const msgs::RobotDescription d = model.robot().Describe();
  ASSERT_EQ(out.joint_positions.size(), d.joint_names.size());
  for (size_t j = 0; j < out.joint_positions.size(); ++j) {
    ASSERT_TRUE(std::isfinite(out.joint_positions[j])) << d.joint_names[j];
    ASSERT_TRUE(std::isfinite(out.joint_velocities[j])) << d.joint_names[j];
    ASSERT_GE(out.joint_positions[j], d.lower_limits[j]) << d.joint_names[j];
    ASSERT_LE(out.joint_positions[j], d.upper_limits[j]) << d.joint_names[j];
  }
  double norm = 0.0;
  for (float q : out.root_orientation) norm += q * q;
  ASSERT_NEAR(norm, 1.0, 1e-5);
  for (float p : out.root_position) ASSERT_TRUE(std::isfinite(p));
  ASSERT_TRUE(std::isfinite(out.residual));
}

TEST(BadInputTest, BrokenFramesAreRejectedAndChangeNothing) {
  const RetargetModel model = LoadRobot("kinema");
  const std::vector<msgs::SmplFrame>& clip = ClipFrames();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<std::pair<std::string, msgs::SmplFrame>> bad;
  msgs::SmplFrame f = clip[10];
  f.joint_positions[31] = nan;
  bad.emplace_back("NaN position", f);
  f = clip[10];
  f.root_translation[1] = inf;
  bad.emplace_back("infinite root", f);
  f = clip[10];
  f.local_rotations[4 * 5 + 2] = nan;
  bad.emplace_back("NaN rotation", f);
  f = clip[10];
  for (int k = 0; k < 4; ++k) f.local_rotations[4 * 7 + k] *= 2.0f;
  bad.emplace_back("non-unit quaternion", f);
  f = clip[10];
  f.root_orientation = {0, 0, 0, 0};
  bad.emplace_back("zero root quaternion", f);
  f = clip[10];
  f.joint_positions[0] = 2e4f;
  bad.emplace_back("position beyond 1e4 m", f);

  RetargetData reference(model), data(model);
  msgs::RobotFrame expected, out, untouched;
  for (int i = 0; i < 10; ++i) {
    Retarget(model, reference, clip[i], &expected);
    Retarget(model, data, clip[i], &out);
  }
  for (const auto& [what, frame] : bad) {
    SCOPED_TRACE(what);
    untouched = out;
    const RetargetResult r = Retarget(model, data, frame, &out);
    EXPECT_EQ(r.status, RetargetStatus::kInvalidInput);
    EXPECT_STRNE(r.reason, "");
    EXPECT_EQ(out.joint_positions, untouched.joint_positions);  // output not written
    EXPECT_EQ(data.frames, 10);
  }
  // The stream goes on exactly as if the bad frames had never come.
  for (size_t i = 10; i < 40; ++i) {
    Retarget(model, reference, clip[i], &expected);
    ASSERT_EQ(Retarget(model, data, clip[i], &out).status, RetargetStatus::kOk);
    ASSERT_EQ(out.joint_positions, expected.joint_positions) << "frame " << i;
  }
}

TEST(BadInputTest, WildButValidFramesNeverGiveNaNOrLimitViolations) {
  for (const std::string robot : {"kinema", "g1", "tpose"}) {
    SCOPED_TRACE(robot);
    const RetargetModel model = LoadRobot(robot);
    RetargetData data(model);
    msgs::RobotFrame out;
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> position(-50.0f, 50.0f), unit(-1.0f, 1.0f);
    std::uniform_int_distribution<int> kind(0, 3);
    const std::vector<msgs::SmplFrame>& clip = ClipFrames();
    for (int i = 0; i < 150; ++i) {
      msgs::SmplFrame f = clip[i % clip.size()];
      f.frame = i;
      switch (kind(rng)) {
        case 0:  // joints scattered over a 100 m cube
          for (float& p : f.joint_positions) p = position(rng);
          break;
        case 1:  // random rotations everywhere
          for (int j = 0; j < msgs::kSmplJointCount; ++j) {
            Eigen::Vector4f q(unit(rng), unit(rng), unit(rng), unit(rng));
            q.normalize();
            for (int k = 0; k < 4; ++k) f.local_rotations[4 * j + k] = q[k];
          }
          for (int k = 0; k < 4; ++k) f.root_orientation[k] = f.local_rotations[k];
          break;
        case 2:  // every joint at one point (a degenerate skeleton)
          for (int j = 0; j < msgs::kSmplJointCount; ++j) {
            for (int k = 0; k < 3; ++k) f.joint_positions[3 * j + k] = 1.0f;
          }
          break;
        default:  // a teleport of the whole body by 1 km
          for (int j = 0; j < msgs::kSmplJointCount; ++j) f.joint_positions[3 * j] += 1000.0f;
          break;
      }
      if (i == 0) {  // a stream whose first frame is already degenerate
        for (float& p : f.joint_positions) p = 0.0f;
      }
      f.fps = i % 7 == 0 ? 0.0f : 30.0f;  // a missing rate falls back to 30 fps
      const RetargetResult r = Retarget(model, data, f, &out);
      ASSERT_EQ(r.status, RetargetStatus::kOk) << r.reason;
      ExpectSane(model, out);
    }
  }
}

TEST(BadInputTest, OutputVectorsOfTheWrongSizeAreResizedAndMisuseIsAnError) {
  const RetargetModel kinema = LoadRobot("kinema"), tpose = LoadRobot("tpose");
  RetargetData data(kinema);
  msgs::RobotFrame out;
  out.joint_positions.assign(3, 7.0f);
  out.joint_velocities.assign(99, 7.0f);
  ASSERT_EQ(Retarget(kinema, data, ClipFrames()[0], &out).status, RetargetStatus::kOk);
  EXPECT_EQ(out.joint_positions.size(), kinema.robot().joints().size());
  EXPECT_EQ(out.joint_velocities.size(), kinema.robot().joints().size());
  EXPECT_EQ(out.model_hash, kinema.robot().hash());
  EXPECT_THROW(Retarget(tpose, data, ClipFrames()[0], &out), std::invalid_argument);
  EXPECT_THROW(Retarget(kinema, data, ClipFrames()[0], nullptr), std::invalid_argument);
}

TEST(BadInputTest, AFrameGapIsNotPaperedOver) {
  // Frames 0..19, then 30..: the velocity of the frame after the gap spans the gap.
  const RetargetModel model = LoadRobot("kinema");
  RetargetData data(model);
  msgs::RobotFrame out;
  const std::vector<msgs::SmplFrame>& clip = ClipFrames();
  for (int i = 0; i < 20; ++i) Retarget(model, data, clip[i], &out);
  const Eigen::VectorXd before = data.q_prev;
  ASSERT_EQ(Retarget(model, data, clip[30], &out).status, RetargetStatus::kOk);
  EXPECT_EQ(out.frame, 30u);
  EXPECT_EQ(data.last_frame, 30u);
  // qd = (q30 - q19) / (11 / 30 s)
  const RobotJoint& knee = model.robot().joints()[model.robot().JointIndex("left_knee_joint")];
  const double expected =
      (data.q_prev[knee.qpos_address] - before[knee.qpos_address]) / (11.0 / 30.0);
  EXPECT_NEAR(out.joint_velocities[model.robot().JointIndex("left_knee_joint")], expected, 1e-4);
}

}  // namespace
}  // namespace kinema::retarget
