// The drafted mappings against the hand-written ones on the real clip (a person hopping and
// jumping, 644 frames at 30 fps) and its mirror: retargeted with the project's retargeting
// library as clip_quality_test.cc does, the draft's mean position error is within 20 % of the
// hand-written config's, with no joint-limit violation and planted feet that stay put.
#include <gtest/gtest.h>

#include <cstdio>

#include "msgs/runtime/config.h"
#include "retarget/batch.h"
#include "retarget/mapping_draft/mapping_draft.h"
#include "tests/retarget/fixtures.h"

namespace kinema::mapping_draft {
namespace {

using retarget::testing::SharedPath;
using retarget::testing::SourcePath;

struct Case {
  std::string config;  // the hand-written retarget.yaml, source tree
  std::string mjcf;    // the robot
};

Case CaseOf(const std::string& robot) {
  if (robot == "g1") {
    return {SourcePath("assets/robots/unitree_g1/retarget.yaml"),
            SharedPath("robots/unitree_g1/g1_mj222.xml")};
  }
  if (robot == "h1") {
    return {SourcePath("assets/robots/unitree_h1/retarget.yaml"),
            SharedPath("robots/menagerie/unitree_h1/h1.xml")};
  }
  return {SourcePath("assets/robots/kinema_humanoid/retarget.yaml"),
          SourcePath("assets/robots/kinema_humanoid/kinema_humanoid.xml")};
}

class DraftQualityTest : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(DraftQualityTest, RetargetsTheRealClipWithinAFifthOfTheHandWrittenConfigsError) {
  const auto [robot, mirrored] = GetParam();
  const Case c = CaseOf(robot);
  const retarget::RetargetModel hand = retarget::RetargetModel::Load(c.config, {}, c.mjcf);
  const RobotConfigDraft draft = DraftRobotConfigs(c.mjcf);
  const retarget::RetargetModel drafted = retarget::RetargetModel::Create(
      retarget::RobotModel::Load(c.mjcf),
      retarget::ParseMappingConfig(msgs::Config::Parse(draft.retarget_yaml, "draft"), "draft"));

  const std::vector<msgs::SmplFrame>& clip = retarget::testing::ClipFrames(mirrored);
  const retarget::QualityMetrics h = retarget::RetargetMotion(hand, clip, 30.0, true).metrics;
  const retarget::QualityMetrics d = retarget::RetargetMotion(drafted, clip, 30.0, true).metrics;
  std::printf(
      "%s%s: position error mean %.2f mm hand-written, %.2f mm drafted (%.2fx); against "
      "the plainly scaled human %.2f, %.2f mm\n",
      robot.c_str(), mirrored ? " (mirrored clip)" : "", h.position_error_mean_mm,
      d.position_error_mean_mm, d.position_error_mean_mm / h.position_error_mean_mm,
      h.scaled_error_mean_mm, d.scaled_error_mean_mm);
  EXPECT_LE(d.position_error_mean_mm, 1.2 * h.position_error_mean_mm);
  EXPECT_EQ(d.rejected_frames, 0);
  EXPECT_EQ(d.joint_limit_violations, 0);
  EXPECT_GT(d.planted_corner_frames, 1000);  // the soles it drafted are planted
  EXPECT_LE(d.foot_slide_mean_mm, 0.5);
  EXPECT_LE(d.penetration_max_mm, 10.0);
}

INSTANTIATE_TEST_SUITE_P(Robots, DraftQualityTest,
                         ::testing::Combine(::testing::Values("kinema", "g1", "h1"),
                                            ::testing::Bool()),
                         [](const ::testing::TestParamInfo<DraftQualityTest::ParamType>& info) {
                           return std::get<0>(info.param) +
                                  (std::get<1>(info.param) ? "_mirrored" : "");
                         });

}  // namespace
}  // namespace kinema::mapping_draft
