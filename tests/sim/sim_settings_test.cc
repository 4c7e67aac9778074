#include "sim/sim_settings.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

SimSettings FromYaml(const std::string& yaml) {
  return LoadSimSettings(msgs::Config::Parse(yaml, "test.yaml"));
}

TEST(SimSettingsTest, DefaultsAreThoseDocumented) {
  const SimSettings s = FromYaml("");
  EXPECT_EQ(s.robot.fps, 30.0);
  EXPECT_EQ(s.checks.max_body_speed_mps, 15.0);
  EXPECT_EQ(s.checks.max_joint_speed_radps, 40.0);
  EXPECT_EQ(s.checks.min_body_height_m, -0.05);
  EXPECT_TRUE(s.physics.free);
  EXPECT_TRUE(s.physics.assisted);
  EXPECT_EQ(s.network.retarget_endpoint, "ipc:///tmp/kinema/retarget.pub");
  EXPECT_EQ(s.network.pub_endpoint, "ipc:///tmp/kinema/sim.pub");
  EXPECT_EQ(s.render.video, "mp4");
  EXPECT_TRUE(s.dynamics.enabled);
  EXPECT_EQ(s.dynamics.smoothing_frames, 5);
  EXPECT_EQ(s.dynamics.contact_tolerance_frames, 1);
  EXPECT_EQ(s.dynamics.friction_coefficient, 0.7);
  EXPECT_EQ(s.dynamics.zmp_margin_m, 0.05);
  EXPECT_EQ(s.checks.max_unsupported_force_ratio, 0.15);
  EXPECT_EQ(s.checks.max_zmp_outside_fraction, 0.2);
  EXPECT_EQ(s.checks.advisory, (std::vector<std::string>{"no_fall", "torque", "assistance"}));
}

TEST(SimSettingsTest, TheCommittedRobotConfigsSayWhatTheDefaultsAre) {
  const SimSettings defaults = FromYaml("");
  for (const std::string robot : {"unitree_g1", "kinema_humanoid"}) {
    const SimSettings s = LoadSimSettings(msgs::Config::Load(
        std::string(KINEMA_SOURCE_DIR) + "/assets/robots/" + robot + "/sim.yaml", {}));
    EXPECT_EQ(s.dynamics.smoothing_frames, defaults.dynamics.smoothing_frames) << robot;
    EXPECT_EQ(s.dynamics.contact_tolerance_frames, defaults.dynamics.contact_tolerance_frames);
    EXPECT_EQ(s.dynamics.friction_coefficient, defaults.dynamics.friction_coefficient);
    EXPECT_EQ(s.dynamics.zmp_margin_m, defaults.dynamics.zmp_margin_m);
    EXPECT_EQ(s.checks.max_unsupported_force_ratio, defaults.checks.max_unsupported_force_ratio);
    EXPECT_EQ(s.checks.max_zmp_outside_fraction, defaults.checks.max_zmp_outside_fraction);
    EXPECT_EQ(s.checks.advisory, defaults.checks.advisory) << robot;
  }
}

TEST(SimSettingsTest, AnAdvisoryCheckMustExistAndTheDynamicsWindowMustBeCentred) {
  EXPECT_EQ(FromYaml("checks: {advisory: []}").checks.advisory.size(), 0u);
  try {
    FromYaml("checks: {advisory: [no_fal]}");
    FAIL();
  } catch (const msgs::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("\"no_fal\""), std::string::npos) << what;
    EXPECT_NE(what.find("no_fall"), std::string::npos) << what;
  }
  EXPECT_THROW(FromYaml("dynamics: {smoothing_frames: 4}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("dynamics: {smoothing_frames: 3, contact_tolerance_frames: 2}"),
               msgs::ConfigError);
  EXPECT_THROW(FromYaml("dynamics: {friction_coefficient: 0}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("dynamics: {zmp_margin_m: -0.01}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("dynamics: {smoothing_frame: 5}"), msgs::ConfigError);
}

TEST(SimSettingsTest, TheCommittedG1ConfigNamesTheShippedFilesBesideIt) {
  SimSettings s = LoadSimSettings(msgs::Config::Load(testing::G1Config(), {}));
  EXPECT_EQ(s.robot.feet,
            (std::vector<std::string>{"left_ankle_roll_link", "right_ankle_roll_link"}));
  EXPECT_EQ(s.physics.fall_min_root_height_m, 0.45);
  // Relative to the config file; the product never needs ../shared.
  ResolveRobotFiles(testing::G1Config(), {}, &s.robot);
  const std::string dir = std::string(KINEMA_SOURCE_DIR) + "/assets/robots/unitree_g1/";
  EXPECT_EQ(s.robot.mjcf, dir + "g1.xml");
  EXPECT_EQ(s.robot.scene, dir + "scene.xml");
  // A file given with --set stays as given (relative to the working directory).
  SimSettings given =
      LoadSimSettings(msgs::Config::Load(testing::G1Config(), {"robot.mjcf=x.xml"}));
  ResolveRobotFiles(testing::G1Config(), {"robot.mjcf=x.xml"}, &given.robot);
  EXPECT_EQ(given.robot.mjcf, "x.xml");
  EXPECT_EQ(given.robot.scene, dir + "scene.xml");
}

TEST(SimSettingsTest, ReadsMapsPairsAndInfinity) {
  const SimSettings s = FromYaml(R"(
physics:
  pd_kp: 80
  pd_gains: {"*_knee_joint": [150, 4], hip: [1, 2]}
  torque_limits: {"*": 30}
checks:
  max_falls: .inf
  joint_speed_limits: {"*_knee_joint": 20}
kinematic:
  self_collision_exclude: [[a, b], [c, d]]
)");
  EXPECT_EQ(s.physics.pd_kp, 80);
  EXPECT_EQ(s.physics.pd_gains.at("*_knee_joint"), std::make_pair(150.0, 4.0));
  EXPECT_EQ(s.physics.torque_limits.at("*"), 30);
  EXPECT_TRUE(std::isinf(s.checks.max_falls));
  EXPECT_EQ(s.checks.joint_speed_limits.at("*_knee_joint"), 20);
  ASSERT_EQ(s.kinematic.self_collision_exclude.size(), 2u);
  EXPECT_EQ(s.kinematic.self_collision_exclude[1],
            std::make_pair(std::string("c"), std::string("d")));
}

TEST(SimSettingsTest, ATypoIsAnErrorNamingTheValidKeys) {
  try {
    FromYaml("checks:\n  max_penetraton_m: 0.1\n");
    FAIL();
  } catch (const msgs::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("checks.max_penetraton_m"), std::string::npos) << what;
    EXPECT_NE(what.find("max_penetration_m"), std::string::npos) << what;
  }
}

TEST(SimSettingsTest, OutOfRangeValuesAreErrors) {
  EXPECT_THROW(FromYaml("robot: {fps: 0}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("render: {video: avi}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("render: {width: 5}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("kinematic: {foot_contact_distance_m: -1}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("physics: {pd_gains: {a: [1]}}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("physics: {torque_limits: {a: -3}}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("checks: {max_falls: .nan}"), msgs::ConfigError);
  EXPECT_THROW(FromYaml("checks: {max_penetration_m: deep}"), msgs::ConfigError);
}

TEST(SimSettingsTest, PatternsAreGlobs) {
  EXPECT_TRUE(MatchesPattern("*_knee_joint", "left_knee_joint"));
  EXPECT_TRUE(MatchesPattern("left_?ip_*", "left_hip_roll_joint"));
  EXPECT_FALSE(MatchesPattern("*_knee_joint", "left_knee_link"));
}

}  // namespace
}  // namespace kinema::sim
