// Mapping configs: the committed ones parse and fit their robots; mistakes are errors that name
// the file, the key and what is wrong (a missing body is named at start-up).
#include "retarget/mapping.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "retarget/ik/retarget.h"
#include "tests/retarget/fixtures.h"

namespace kinema::retarget {
namespace {

using testing::LoadRobot;
using testing::SourcePath;

MappingConfig Parse(const std::string& yaml) {
  return ParseMappingConfig(msgs::Config::Parse(yaml, "robot.yaml"), "robot.yaml");
}

void ExpectConfigError(const std::string& yaml, const std::vector<std::string>& needles) {
  try {
    Parse(yaml);
    ADD_FAILURE() << "accepted:\n" << yaml;
  } catch (const msgs::ConfigError& e) {
    for (const std::string& needle : needles) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
          << "missing \"" << needle << "\" in: " << e.what();
    }
  }
}

const char kMinimal[] = R"(
targets:
  pelvis: {body: pelvis}
feet:
  left: {body: left_foot}
  right: {body: right_foot}
)";

TEST(MappingTest, TheCommittedConfigsLoadAndFitTheirRobots) {
  for (const std::string name : {"kinema", "g1", "tpose"}) {
    SCOPED_TRACE(name);
    const RetargetModel model = LoadRobot(name);
    EXPECT_GE(model.targets().size(), 15u);
    EXPECT_TRUE(model.has_feet());
    EXPECT_GT(model.robot_leg_length(), 0.4);
    EXPECT_GT(model.robot_arm_length(), 0.2);
    EXPECT_GT(model.standing_pelvis_height(), 0.5);
    // Initial pose: within limits, feet on the ground.
    for (const RobotJoint& j : model.robot().joints()) {
      EXPECT_GE(model.initial_qpos()[j.qpos_address], j.lower) << j.name;
      EXPECT_LE(model.initial_qpos()[j.qpos_address], j.upper) << j.name;
    }
  }
  const MappingConfig kinema = LoadMappingConfig(SourcePath(testing::kKinemaConfig));
  EXPECT_EQ(kinema.robot_mjcf, SourcePath("assets/robots/kinema_humanoid/kinema_humanoid.xml"));
  EXPECT_NEAR(kinema.rest_pose.at("left_shoulder_roll_joint"), M_PI / 2, 1e-12);  // degrees read
  EXPECT_FALSE(kinema.feet[0].sole_auto == kinema.feet[1].sole_auto);  // both forms are used
}

TEST(MappingTest, MeasuredAndGivenSolesAgree) {
  // kinema_humanoid's left sole is measured from its box, the right one is given in the config.
  const RetargetModel model = LoadRobot("kinema");
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d left = model.feet()[0].corners_rest[k];
    const Eigen::Vector3d right = model.feet()[1].corners_rest[k];
    EXPECT_NEAR(left.x(), right.x(), 1e-9) << k;
    EXPECT_NEAR(left.y(), right.y(), 1e-9) << k;
    EXPECT_NEAR(left.z(), right.z(), 1e-9) << k;
  }
  EXPECT_NEAR(model.feet()[0].corners_rest[0].x(), -0.06, 1e-9);
  EXPECT_NEAR(model.feet()[0].corners_rest[2].x(), 0.14, 1e-9);
  EXPECT_NEAR(model.feet()[0].corners_rest[0].z(), -0.06, 1e-9);
}

TEST(MappingTest, AConfigNamingNoRobotFileSaysHowToGiveOne) {
  try {
    RetargetModel::Load(SourcePath(testing::kG1Config), {"robot.mjcf=''"});
    FAIL() << "loaded without a robot";
  } catch (const RetargetError& e) {
    EXPECT_NE(std::string(e.what()).find("--robot PATH"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("robot.mjcf"), std::string::npos) << e.what();
  }
  // The shipped G1 config names the model beside it; --set and the argument replace it.
  EXPECT_EQ(RetargetModel::Load(SourcePath(testing::kG1Config)).robot().name(), "g1_29dof_rev_1_0");
  const RetargetModel g1 = RetargetModel::Load(
      SourcePath(testing::kG1Config), {"robot.mjcf=" + testing::SharedPath(testing::kG1Mjcf)});
  EXPECT_EQ(g1.robot().name(), "g1_29dof_rev_1_0");
}

TEST(MappingTest, ABodyTheModelLacksIsAnErrorAtStartUpNamingIt) {
  try {
    LoadRobot("kinema", {"targets.left_wrist.body=left_palm", "feet.right.body=right_hoof",
                         "rest_pose.left_wing_joint=10"});
    FAIL() << "accepted missing bodies";
  } catch (const RetargetError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("retarget.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("targets.left_wrist.body: body \"left_palm\" is not in robot "
                        "kinema_humanoid"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("\"right_hoof\""), std::string::npos) << what;  // every problem at once
    EXPECT_NE(what.find("joint \"left_wing_joint\""), std::string::npos) << what;
    EXPECT_NE(what.find("left_hand"), std::string::npos) << what;  // the bodies that do exist
  }
  try {
    LoadRobot("kinema", {"self_collision.exclude=[[left_hand, left_talon]]"});
    FAIL() << "accepted a missing excluded body";
  } catch (const RetargetError& e) {
    EXPECT_NE(std::string(e.what()).find("self_collision.exclude: \"left_talon\""),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LoadRobot("kinema", {"robot.root_body=torso"}), RetargetError);
  EXPECT_THROW(LoadRobot("kinema", {"initial_pose.keyframe=sit"}), RetargetError);
}

TEST(MappingTest, MistakesInTheFileAreErrorsNamingTheKey) {
  ExpectConfigError(std::string(kMinimal) + "solvr: {iterations: 3}\n",
                    {"robot.yaml", "unknown key solvr", "valid:", "solver"});
  ExpectConfigError(std::string(kMinimal) + "solver: {iteration: 3}\n",
                    {"solver.iteration", "iterations"});
  ExpectConfigError("targets:\n  left_hand: {body: x}\n", {"targets.left_hand", "left_wrist"});
  ExpectConfigError("targets:\n  pelvis: {position_weight: 1}\n", {"targets.pelvis.body"});
  ExpectConfigError("targets:\n  pelvis: {body: p, position_weight: -1}\n",
                    {"targets.pelvis.position_weight", ">= 0"});
  ExpectConfigError("targets:\n  pelvis: {body: p, position_offset: [1, 2]}\n",
                    {"position_offset", "3 numbers"});
  ExpectConfigError(std::string(kMinimal) + "scale: {legs: big}\n", {"scale.legs", "auto"});
  ExpectConfigError(std::string(kMinimal) + "scale: {arms: -1}\n", {"scale.arms", "> 0"});
  ExpectConfigError(std::string(kMinimal) + "balance: {preview_frame: 3}\n",
                    {"balance.preview_frame", "preview_frames"});
  ExpectConfigError(std::string(kMinimal) + "balance: {preview_frames: -1}\n",
                    {"balance.preview_frames", "[0, 120]"});
  ExpectConfigError(std::string(kMinimal) + "balance: {max_shift: -0.1}\n",
                    {"balance.max_shift", ">= 0"});
  ExpectConfigError(std::string(kMinimal) + "contact: {foot_separation: -1}\n",
                    {"contact.foot_separation", ">= 0"});
  ExpectConfigError(std::string(kMinimal) + "contact: {sole_clearance: -0.01}\n",
                    {"contact.sole_clearance", ">= 0"});
  ExpectConfigError(std::string(kMinimal) + "contact: {speed_on: 1, speed_off: 0.5}\n",
                    {"contact.speed_off", "contact.speed_on"});
  ExpectConfigError(
      "targets:\n  pelvis: {body: p}\nfeet:\n  left: {body: a, heel_x: 0}\n"
      "  right: {body: b}\n",
      {"feet.left", "heel_x, toe_x, half_width and bottom_z"});
  ExpectConfigError("targets:\n  pelvis: {body: p}\n", {"feet", "contact.enabled: false"});
  ExpectConfigError(std::string(kMinimal) + "bone_correction: 2\n", {"bone_correction", "[0, 1]"});
  ExpectConfigError(std::string(kMinimal) + "self_collision: {clearance: 0.05}\n",
                    {"self_collision.activation", "self_collision.clearance"});
  ExpectConfigError(std::string(kMinimal) + "self_collision: {max_rows: 0}\n",
                    {"self_collision.max_rows", "[1, 256]"});
  ExpectConfigError(std::string(kMinimal) + "self_collision: {margin: 1}\n",
                    {"self_collision.margin", "activation"});
  ExpectConfigError(std::string(kMinimal) + "solver: {max_joint_speed: 0}\n",
                    {"solver.max_joint_speed", "> 0"});
  ExpectConfigError(std::string(kMinimal) + "contact: {contact_distance: -0.01}\n",
                    {"contact.contact_distance", ">= 0"});
  // Without contact handling no feet are needed.
  EXPECT_NO_THROW(Parse("targets:\n  pelvis: {body: p}\ncontact: {enabled: false}\n"));
}

TEST(MappingTest, ValuesAreReadWithTheirUnits) {
  const MappingConfig m = Parse(R"(
targets:
  pelvis: {body: pelvis, rotation_offset: [90, 0, 0], position_offset: [0, 0, 0.1]}
rest_pose: {left_shoulder_roll_joint: 45}
initial_pose: {root_height: 0.7, joints: {knee: -30}}
scale: {global: 0.8, arms: auto}
height_offset: 0.02
feet:
  left: {body: l, heel_x: -0.1, toe_x: 0.2, half_width: 0.05, bottom_z: -0.04}
  right: {body: r}
)");
  ASSERT_EQ(m.targets.size(), 1u);
  EXPECT_NEAR(m.targets[0].rotation_offset.x(), M_PI / 2, 1e-12);
  EXPECT_NEAR(m.targets[0].position_offset.z(), 0.1, 1e-12);
  EXPECT_NEAR(m.rest_pose.at("left_shoulder_roll_joint"), M_PI / 4, 1e-12);
  EXPECT_NEAR(m.initial_pose.joints.at("knee"), -M_PI / 6, 1e-12);
  EXPECT_EQ(m.initial_pose.root_height, 0.7);
  EXPECT_EQ(m.scale.global, 0.8);
  EXPECT_FALSE(m.scale.arms.has_value());
  EXPECT_EQ(m.height_offset, 0.02);
  EXPECT_FALSE(m.feet[0].sole_auto);
  EXPECT_TRUE(m.feet[1].sole_auto);
}

}  // namespace
}  // namespace kinema::retarget
