// Quality on the real clip (a person hopping and jumping, 644 frames at 30 fps) and its mirror,
// for the project's robot, the Unitree G1 and the untuned T-pose robot, with the bounds the
// retargeter promises: no joint-limit violation, planted feet that neither slide (<= 5 mm per
// frame) nor sink (<= 10 mm) nor float, feet that do not slide while touching the ground, no
// body inside another, bounded tracking error and no added jitter. The largest position errors
// are the frames where the human's foot or hand passes where the robot's own body is (a crossing
// step, a hand at the hip): the robot's limb stays outside.
#include <gtest/gtest.h>

#include <cmath>

#include "retarget/batch.h"
#include "tests/retarget/fixtures.h"

namespace kinema::retarget {
namespace {

struct Bounds {
  double position_mean_mm, position_max_mm, orientation_mean_deg;
};

class ClipQualityTest : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

Bounds BoundsOf(const std::string& robot) {
  if (robot == "g1") return {25.0, 120.0, 10.0};
  if (robot == "tpose") return {45.0, 240.0, 10.0};
  return {35.0, 120.0, 15.0};
}

TEST_P(ClipQualityTest, MeetsTheBounds) {
  const auto [robot, mirrored] = GetParam();
  const RetargetModel model = testing::LoadRobot(robot);
  const std::vector<msgs::SmplFrame>& clip = testing::ClipFrames(mirrored);
  const BatchResult result = RetargetMotion(model, clip, 30.0, true);
  const QualityMetrics& m = result.metrics;
  std::printf("%s%s\n%s", robot.c_str(), mirrored ? " (mirrored clip)" : "",
              MetricsTable(m).c_str());
  const Bounds b = BoundsOf(robot);
  EXPECT_EQ(m.frames, static_cast<int64_t>(clip.size()));
  EXPECT_EQ(m.rejected_frames, 0);
  EXPECT_EQ(m.joint_limit_violations, 0);
  EXPECT_GT(m.planted_corner_frames, 1000);  // the detector finds the stances
  EXPECT_LE(m.foot_slide_max_mm, 5.0);
  EXPECT_LE(m.foot_slide_mean_mm, 0.5);
  EXPECT_LE(m.penetration_max_mm, 10.0);
  EXPECT_LE(m.float_max_mm, 10.0);
  EXPECT_LE(m.contact_slide_mean_mps, 0.05);
  EXPECT_LE(m.position_error_mean_mm, b.position_mean_mm);
  EXPECT_LE(m.position_error_max_mm, b.position_max_mm);
  EXPECT_LE(m.orientation_error_mean_deg, b.orientation_mean_deg);
  EXPECT_LE(m.jerk_ratio, 2.5);
  EXPECT_EQ(m.self_collision_frames, 0);
  for (const msgs::RobotFrame& f : result.frames) {
    for (float q : f.joint_positions) ASSERT_TRUE(std::isfinite(q));
    for (float v : f.joint_velocities) ASSERT_TRUE(std::isfinite(v));
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, ClipQualityTest,
                         ::testing::Combine(::testing::Values("kinema", "g1", "tpose"),
                                            ::testing::Bool()),
                         [](const ::testing::TestParamInfo<ClipQualityTest::ParamType>& info) {
                           return std::get<0>(info.param) +
                                  (std::get<1>(info.param) ? "_mirrored" : "");
                         });

TEST(ClipQualityTest, TheMirroredClipGivesTheMirroredQuality) {
  // The project's robot is left/right symmetric: the mirrored clip's metrics match closely.
  const RetargetModel model = testing::LoadRobot("kinema");
  const QualityMetrics a = RetargetMotion(model, testing::ClipFrames(false), 30.0, true).metrics;
  const QualityMetrics b = RetargetMotion(model, testing::ClipFrames(true), 30.0, true).metrics;
  EXPECT_NEAR(a.position_error_mean_mm, b.position_error_mean_mm, 2.0);
  EXPECT_NEAR(a.orientation_error_mean_deg, b.orientation_error_mean_deg, 1.0);
  EXPECT_NEAR(static_cast<double>(a.planted_corner_frames),
              static_cast<double>(b.planted_corner_frames), 0.05 * a.planted_corner_frames);
}

}  // namespace
}  // namespace kinema::retarget
