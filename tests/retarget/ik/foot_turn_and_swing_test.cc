// Planted feet that pivot in a turn on the spot, and feet in swing that clear the floor, on the
// project's robot with procedural motions (model/dataset/clip.h): a turn in place and a walk.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "retarget/batch.h"
#include "tests/retarget/fixtures.h"
#include "tests/support/synthesized_frames.h"

namespace kinema::retarget {
namespace {

// The largest change of a joint between consecutive frames, rad, over joints named *hip_yaw*.
double MaxHipYawStep(const RetargetModel& model, const std::vector<msgs::RobotFrame>& frames) {
  double step = 0.0;
  const auto& joints = model.robot().joints();
  for (size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].name.find("hip_yaw") == std::string::npos) continue;
    for (size_t t = 1; t < frames.size(); ++t) {
      step = std::max<double>(
          step, std::abs(frames[t].joint_positions[j] - frames[t - 1].joint_positions[j]));
    }
  }
  return step;
}

// How close a joint named *hip_yaw* comes to one of its limits over the run, rad.
double HipYawLimitMargin(const RetargetModel& model, const std::vector<msgs::RobotFrame>& frames) {
  double margin = std::numeric_limits<double>::infinity();
  const auto& joints = model.robot().joints();
  for (size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].name.find("hip_yaw") == std::string::npos) continue;
    for (const msgs::RobotFrame& frame : frames) {
      const double q = frame.joint_positions[j];
      margin = std::min({margin, q - joints[j].lower, joints[j].upper - q});
    }
  }
  return margin;
}

TEST(FootTurnAndSwingTest, APlantedFootPivotsInATurnInsteadOfWindingTheHipUp) {
  const std::vector<msgs::SmplFrame> turn = kinema::testing::SynthesizedFrames("turn_in_place", 3);
  const RetargetModel pivoting = testing::LoadRobot("kinema");
  // The reference holds the heading as a foot that never pivots did: without foot_separation,
  // which would move such a foot out as the legs cross over it.
  const RetargetModel holding =
      testing::LoadRobot("kinema", {"contact.pivot_after=100", "contact.foot_separation=0"});
  const BatchResult with_pivot = RetargetMotion(pivoting, turn, 30.0, true);
  const BatchResult without = RetargetMotion(holding, turn, 30.0, true);
  const double pivot_step = MaxHipYawStep(pivoting, with_pivot.frames);
  const double held_step = MaxHipYawStep(holding, without.frames);
  const double pivot_margin = HipYawLimitMargin(pivoting, with_pivot.frames);
  const double held_margin = HipYawLimitMargin(holding, without.frames);
  std::printf("largest hip-yaw step per frame: %.3f rad pivoting, %.3f rad holding the heading\n",
              pivot_step, held_step);
  std::printf("closest hip yaw to its limit: %.3f rad pivoting, %.3f rad holding the heading\n",
              pivot_margin, held_margin);
  // Holding the heading winds a hip up to its yaw limit, where it snaps round; pivoting keeps both
  // hips well inside their range and never snaps as far. (How far the reference snaps from the
  // limit depends on the last bits of the input, so only the limits are compared with a margin.)
  EXPECT_LT(held_margin, 1e-3);
  EXPECT_GT(pivot_margin, 0.1);
  EXPECT_LT(pivot_step, held_step);
  // The pivot keeps the feet on the ground: planted corners neither sink nor float, and they
  // move only as a turn about the planted part does.
  const QualityMetrics& m = with_pivot.metrics;
  EXPECT_EQ(m.joint_limit_violations, 0);
  EXPECT_GT(m.planted_corner_frames, 100);
  EXPECT_LE(m.penetration_max_mm, 10.0);
  EXPECT_LE(m.float_max_mm, 10.0);
  EXPECT_LE(m.foot_slide_mean_mm, 2.0);
}

TEST(FootTurnAndSwingTest, AFootInSwingStaysAboveTheSwingClearance) {
  const std::vector<msgs::SmplFrame> walk = kinema::testing::SynthesizedFrames("walk_forward", 5);
  const RetargetModel model = testing::LoadRobot("kinema", {"contact.swing_clearance=0.04"});
  RetargetData data(model);
  msgs::RobotFrame out;
  int swing_frames = 0;
  double lowest_in_full_swing = 1e9;
  for (const msgs::SmplFrame& frame : walk) {
    ASSERT_EQ(Retarget(model, data, frame, &out).status, RetargetStatus::kOk);
    for (const FootState& foot : data.feet) {
      if (foot.anchored || foot.swing_floor < 0.04) continue;  // planted, or still ramping
      ++swing_frames;
      for (const Eigen::Vector3d& corner : foot.corners) {
        lowest_in_full_swing = std::min(lowest_in_full_swing, corner.z());
      }
    }
  }
  std::printf("%d foot-frames in full swing; lowest sole corner %.4f m\n", swing_frames,
              lowest_in_full_swing);
  EXPECT_GT(swing_frames, 20);
  EXPECT_GE(lowest_in_full_swing, 0.04 - 2e-3);  // the solver's tolerance
  // Off, the same walk's swing feet pass lower: the bound is what lifts them.
  const RetargetModel off = testing::LoadRobot("kinema", {"contact.swing_clearance=0"});
  RetargetData off_data(off);
  double lowest_off = 1e9;
  for (const msgs::SmplFrame& frame : walk) {
    ASSERT_EQ(Retarget(off, off_data, frame, &out).status, RetargetStatus::kOk);
    for (const FootState& foot : off_data.feet) {
      if (foot.anchored) continue;
      for (const Eigen::Vector3d& c : foot.corners) lowest_off = std::min(lowest_off, c.z());
    }
  }
  EXPECT_LT(lowest_off, 0.02);
}

}  // namespace
}  // namespace kinema::retarget
