// The shipped robots, retargeted from the real motions (the clip, its mirror, the AMASS sample)
// with their committed configs, pass every judged check of the sim node (the H1 on the clip and
// its mirror); and the retargeter's foot-sliding metric measures what the sim's does (the same
// contact rule: a foot within 1 cm of the floor).
#include <gtest/gtest.h>

#include <string>
#include <tuple>

#include "model/motion/motion_input.h"
#include "retarget/batch.h"
#include "retarget/ik/retarget.h"
#include "sim/report/report.h"
#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

// A shipped robot's folder: retarget.yaml and sim.yaml, which name its model files.
std::string RobotDir(const std::string& name) {
  return std::string(KINEMA_SOURCE_DIR) + "/assets/robots/" + name;
}

std::vector<msgs::SmplFrame> Motion(const std::string& name) {
  const std::string data = std::string(KINEMA_SHARED_DIR) + "/data/";
  model::MotionInputOptions options;
  options.mirror = name == "clip_mirrored";
  return model::LoadMotion(
             data + (name == "amass" ? "amass_sample_smplh.npz" : "clip_000000_272.npy"), options)
      .frames;
}

class RetargetedMotionTest : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {
};

TEST_P(RetargetedMotionTest, PassesEveryJudgedCheck) {
  const auto [robot_name, motion] = GetParam();
  const std::string dir = RobotDir(robot_name);
  const retarget::MappingConfig mapping = retarget::LoadMappingConfig(dir + "/retarget.yaml");
  const retarget::RetargetModel model =
      retarget::RetargetModel::Create(testing::CachedRobotModel(mapping.robot_mjcf), mapping);
  const retarget::BatchResult retargeted =
      retarget::RetargetMotion(model, Motion(motion), 30.0, true);
  ASSERT_EQ(retargeted.rejected, 0);

  const std::vector<std::string> overrides = {"render.enabled=false"};
  SimSettings settings = LoadSimSettings(msgs::Config::Load(dir + "/sim.yaml", overrides));
  ResolveRobotFiles(dir + "/sim.yaml", overrides, &settings.robot);
  ASSERT_EQ(settings.robot.mjcf, mapping.robot_mjcf);  // the frames are for the sim's robot
  const SimRobot sim = SimRobot::Make(testing::CachedRobotModel(settings.robot.mjcf),
                                      testing::CachedRobotModel(settings.robot.scene), settings);
  Validation validation(sim, "test", Validation::Mode::kDeferred);
  for (const msgs::RobotFrame& frame : retargeted.frames) {
    ASSERT_FALSE(validation.Add(frame).has_value());
  }
  validation.Run(2);
  const Verdict verdict = Judge(validation.Result(), settings.checks);
  for (const CheckResult& check : verdict.checks) {
    EXPECT_TRUE(check.passed || check.advisory)
        << check.name << ": " << check.metric << " = " << check.value << " (threshold "
        << check.threshold << ")";
  }
  // The two sliding measures agree (corners against contact geoms: within a centimetre a
  // second of each other).
  EXPECT_NEAR(retargeted.metrics.contact_slide_mean_mps, verdict.metrics.at("foot_slide_mean_mps"),
              0.01);
}

std::string Name(const ::testing::TestParamInfo<RetargetedMotionTest::ParamType>& info) {
  return std::get<0>(info.param) + "_" + std::get<1>(info.param);
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, RetargetedMotionTest,
                         ::testing::Combine(::testing::Values("kinema_humanoid", "unitree_g1"),
                                            ::testing::Values("clip", "clip_mirrored", "amass")),
                         Name);
// The H1 on the clip and its mirror; on the AMASS sample it still fails the zmp check (its
// three-point feet), so that case is not claimed here.
INSTANTIATE_TEST_SUITE_P(UnitreeH1, RetargetedMotionTest,
                         ::testing::Combine(::testing::Values("unitree_h1"),
                                            ::testing::Values("clip", "clip_mirrored")),
                         Name);

}  // namespace
}  // namespace kinema::sim
