// The drafter (retarget/mapping_draft/) on the project's kinema_humanoid, whose structure is
// known from its MJCF, on the Unitree G1 and H1, and on bad input: what it finds, that the
// drafts load with the project's own loaders and fit the robot, where it says it is unsure, and
// one-line errors for files it cannot draft for.
#include "retarget/mapping_draft/mapping_draft.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "msgs/runtime/config.h"
#include "retarget/ik/retarget_model.h"
#include "retarget/mapping_draft/humanoid_structure.h"
#include "sim/sim_robot.h"
#include "tests/retarget/fixtures.h"

namespace kinema::mapping_draft {
namespace {

using retarget::testing::SharedPath;
using retarget::testing::SourcePath;

constexpr double kDegree = M_PI / 180.0;

struct Robot {
  std::string mjcf, scene;
};

Robot Kinema() {
  return {SourcePath("assets/robots/kinema_humanoid/kinema_humanoid.xml"),
          SourcePath("assets/robots/kinema_humanoid/scene.xml")};
}
Robot G1() {
  return {SharedPath("robots/unitree_g1/g1_mj222.xml"),
          SharedPath("robots/unitree_g1/scene_mj222.xml")};
}
Robot H1() {
  return {SharedPath("robots/menagerie/unitree_h1/h1.xml"),
          SharedPath("robots/menagerie/unitree_h1/scene.xml")};
}

std::string Name(const mjModel& m, int body) { return m.names + m.name_bodyadr[body]; }
std::string JointName(const mjModel& m, int joint) { return m.names + m.name_jntadr[joint]; }

double RestAngle(const HumanoidStructure& h, const mjModel& m, const std::string& joint) {
  const auto it = h.rest_pose.find(mj_name2id(&m, mjOBJ_JOINT, joint.c_str()));
  return it == h.rest_pose.end() ? 0.0 : it->second;
}

// kinema_humanoid.xml, by hand: thighs, shins, feet, upper arms, forearms, hands by name; the
// feet's sole boxes 0.20 x 0.09 m centred 4 cm ahead of the ankle and 4.5 cm below it (half
// height 1.5 cm); arms down in the zero pose; a "stand" keyframe with bent knees.
TEST(HumanoidStructureTest, FindsKinemaHumanoidsLimbsJointsAndSoles) {
  const retarget::RobotModel robot = retarget::RobotModel::Load(Kinema().mjcf);
  const mjModel& m = robot.model();
  const HumanoidStructure h = FindHumanoidStructure(robot, Kinema().mjcf, {});
  EXPECT_EQ(Name(m, h.root), "pelvis");
  EXPECT_EQ(Name(m, h.chest), "torso");
  ASSERT_GE(h.head, 0);
  EXPECT_EQ(Name(m, h.head), "head");
  const char* sides[2] = {"left", "right"};
  for (int side = 0; side < 2; ++side) {
    const std::string s = sides[side];
    const LegStructure& leg = h.legs[side];
    EXPECT_EQ(JointName(m, leg.knee_joint), s + "_knee_joint");
    EXPECT_EQ(JointName(m, leg.hip_flexion_joint), s + "_hip_pitch_joint");
    EXPECT_EQ(JointName(m, leg.ankle_flexion_joint), s + "_ankle_pitch_joint");
    EXPECT_EQ(Name(m, leg.foot), s + "_foot");
    EXPECT_EQ(leg.toe_body, -1);
    // All three hip joints share one origin, so the hip is the last of them (the thigh).
    EXPECT_EQ(Name(m, leg.hip.body), s + "_thigh");
    EXPECT_LT(leg.hip.offset.norm(), 1e-9);
    EXPECT_EQ(Name(m, leg.knee.body), s + "_shin");
    EXPECT_EQ(Name(m, leg.ankle.body), s + "_foot");
    EXPECT_NEAR(leg.sole.heel_x, -0.06, 1e-9);
    EXPECT_NEAR(leg.sole.toe_x, 0.14, 1e-9);
    EXPECT_NEAR(leg.sole.half_width, 0.045, 1e-9);
    EXPECT_NEAR(leg.sole.sole_y, 0.0, 1e-9);
    EXPECT_NEAR(leg.sole.bottom_z, -0.06, 1e-9);
    EXPECT_NEAR(leg.length, 0.60, 1e-9);  // thigh 0.30 + shin 0.30
    const ArmStructure& arm = h.arms[side];
    EXPECT_EQ(JointName(m, arm.elbow_joint), s + "_elbow_joint");
    EXPECT_EQ(Name(m, arm.shoulder.body), s + "_upper_arm");
    EXPECT_EQ(Name(m, arm.elbow.body), s + "_forearm");
    EXPECT_EQ(Name(m, arm.hand), s + "_hand");
    EXPECT_EQ(Name(m, arm.wrist.body), s + "_hand");
  }
  // T-pose: the shoulder roll raises each arm a quarter turn; the elbows are straight already.
  EXPECT_NEAR(RestAngle(h, m, "left_shoulder_roll_joint"), 90 * kDegree, 1e-9);
  EXPECT_NEAR(RestAngle(h, m, "right_shoulder_roll_joint"), -90 * kDegree, 1e-9);
  EXPECT_EQ(RestAngle(h, m, "left_elbow_joint"), 0.0);
  EXPECT_EQ(h.keyframe, "stand");
  EXPECT_FALSE(h.bent_knees);  // the keyframe's knees are bent already
  EXPECT_FALSE(h.bent_elbows);
  for (const JointDrive& d : h.drives) EXPECT_TRUE(d.servo) << JointName(m, d.joint);
  EXPECT_GT(h.height, 1.0);
  EXPECT_LT(h.height, 1.5);
}

TEST(HumanoidStructureTest, FindsTheG1sWristBodiesAndItsHeadOnTheTorso) {
  const retarget::RobotModel robot = retarget::RobotModel::Load(G1().mjcf);
  const mjModel& m = robot.model();
  const HumanoidStructure h = FindHumanoidStructure(robot, G1().mjcf, {});
  EXPECT_EQ(Name(m, h.chest), "torso_link");
  EXPECT_EQ(h.head, -1);
  EXPECT_EQ(Name(m, h.head_point.body), "torso_link");
  for (int side = 0; side < 2; ++side) {
    const std::string s = side == 0 ? "left" : "right";
    EXPECT_EQ(JointName(m, h.legs[side].knee_joint), s + "_knee_joint");
    EXPECT_EQ(Name(m, h.legs[side].foot), s + "_ankle_roll_link");
    EXPECT_EQ(JointName(m, h.arms[side].elbow_joint), s + "_elbow_joint");
    EXPECT_EQ(Name(m, h.arms[side].hand), s + "_wrist_yaw_link");
    // The four contact spheres (radius 5 mm) at x -0.05 and 0.12, y +-0.025 and +-0.03, 3 cm
    // below the ankle-roll link: the sole touches at their bottoms.
    EXPECT_NEAR(h.legs[side].sole.heel_x, -0.05, 1e-6);
    EXPECT_NEAR(h.legs[side].sole.toe_x, 0.12, 1e-6);
    EXPECT_NEAR(h.legs[side].sole.half_width, 0.03, 1e-6);
    EXPECT_NEAR(h.legs[side].sole.bottom_z, -0.035, 1e-6);
  }
  // Arms down with the forearms pointing forward at zero: roll out, elbow straightened.
  EXPECT_NEAR(RestAngle(h, m, "left_shoulder_roll_joint"), 90 * kDegree, 3 * kDegree);
  EXPECT_NEAR(RestAngle(h, m, "right_shoulder_roll_joint"), -90 * kDegree, 3 * kDegree);
  EXPECT_NEAR(RestAngle(h, m, "left_elbow_joint"), 90 * kDegree, 5 * kDegree);
  EXPECT_EQ(h.keyframe, "stand");
  EXPECT_TRUE(h.bent_knees);  // its keyframe stands on straight legs
}

TEST(HumanoidStructureTest, PlacesTheH1sWristAtItsHandSphereAndDrivesItsMotorsWithPdGains) {
  const retarget::RobotModel robot = retarget::RobotModel::Load(H1().mjcf);
  const mjModel& m = robot.model();
  const HumanoidStructure h = FindHumanoidStructure(robot, H1().mjcf, {});
  for (int side = 0; side < 2; ++side) {
    const ArmStructure& arm = h.arms[side];
    EXPECT_EQ(arm.hand, m.jnt_bodyid[arm.elbow_joint]);  // no body beyond the forearm
    // The hand sphere (radius 0.033) at (0.28, 0, -0.015) on the elbow link.
    EXPECT_NEAR((arm.wrist.offset - Eigen::Vector3d(0.28, 0, -0.015)).norm(), 0, 1e-6);
    EXPECT_NEAR(h.legs[side].sole.heel_x, -0.035, 1e-6);
    EXPECT_NEAR(h.legs[side].sole.toe_x, 0.14, 1e-6);
    EXPECT_NEAR(h.legs[side].sole.half_width, 0.03, 1e-6);
    EXPECT_NEAR(h.legs[side].sole.bottom_z, -0.07, 1e-6);
  }
  EXPECT_TRUE(h.keyframe.empty());  // h1.xml has none (scene.xml has)
  EXPECT_TRUE(h.bent_knees);
  EXPECT_TRUE(h.bent_elbows);
  ASSERT_EQ(h.drives.size(), 19u);
  for (const JointDrive& d : h.drives) {
    EXPECT_FALSE(d.servo);
    EXPECT_FALSE(d.estimated);
    const int a = mj_name2id(&m, mjOBJ_ACTUATOR, JointName(m, d.joint).c_str());
    ASSERT_GE(a, 0);
    EXPECT_DOUBLE_EQ(d.torque_limit, m.actuator_ctrlrange[2 * a + 1]);
    EXPECT_DOUBLE_EQ(GainsForTorqueLimit(d.torque_limit).kp, 1.5 * d.torque_limit);
  }
}

// Both drafts of each robot load with the loaders the programs use, and fit the robot and its
// scene; every UNSURE item is marked in its file.
class DraftLoadTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DraftLoadTest, LoadsWithTheProjectsLoadersAndMarksWhatItIsUnsureOf) {
  const Robot r = GetParam() == "kinema" ? Kinema() : GetParam() == "g1" ? G1() : H1();
  const RobotConfigDraft draft = DraftRobotConfigs(r.mjcf);
  const retarget::MappingConfig mapping =
      retarget::ParseMappingConfig(msgs::Config::Parse(draft.retarget_yaml, "draft"), "draft");
  const retarget::RetargetModel model =
      retarget::RetargetModel::Create(retarget::RobotModel::Load(r.mjcf), mapping);
  EXPECT_EQ(model.targets().size(), 17u);
  EXPECT_TRUE(model.has_feet());
  sim::SimSettings settings = sim::LoadSimSettings(msgs::Config::Parse(draft.sim_yaml, "draft"));
  settings.robot.mjcf = r.mjcf;
  settings.robot.scene = r.scene;
  const sim::SimRobot sim_robot = sim::SimRobot::Load(settings);
  EXPECT_EQ(sim_robot.feet().size(), 2u);

  size_t marked = 0;
  for (const std::string* text : {&draft.retarget_yaml, &draft.sim_yaml}) {
    for (size_t at = text->find("# UNSURE: "); at != std::string::npos;
         at = text->find("# UNSURE: ", at + 1)) {
      ++marked;
    }
  }
  EXPECT_EQ(marked, draft.unsure.size()) << UnsureList(draft);
  std::printf("%s is unsure of:\n%s", GetParam().c_str(), UnsureList(draft).c_str());
}

INSTANTIATE_TEST_SUITE_P(Robots, DraftLoadTest, ::testing::Values("kinema", "g1", "h1"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

TEST(MappingDraftTest, IsUnsureOfTheHeadAndWristsARobotHasNoBodiesFor) {
  const auto keys = [](const RobotConfigDraft& d) {
    std::set<std::string> k;
    for (const UnsureItem& item : d.unsure) k.insert(item.file + " " + item.key);
    return k;
  };
  const std::set<std::string> kinema = keys(DraftRobotConfigs(Kinema().mjcf));
  const std::set<std::string> g1 = keys(DraftRobotConfigs(G1().mjcf));
  const std::set<std::string> h1 = keys(DraftRobotConfigs(H1().mjcf));
  EXPECT_EQ(kinema.count("retarget.yaml targets.head"), 0u);
  EXPECT_EQ(g1.count("retarget.yaml targets.head"), 1u);
  EXPECT_EQ(g1.count("retarget.yaml targets.left_wrist"), 0u);
  EXPECT_EQ(h1.count("retarget.yaml targets.head"), 1u);
  EXPECT_EQ(h1.count("retarget.yaml targets.left_wrist"), 1u);
  EXPECT_EQ(h1.count("retarget.yaml targets.right_wrist"), 1u);
}

TEST(MappingDraftTest, WritesBothFilesAndOverwritesOnlyWhenAllowed) {
  const std::string dir = std::string(KINEMA_BUILD_DIR) + "/mapping_draft_test_out";
  std::filesystem::remove_all(dir);
  const RobotConfigDraft draft = DraftRobotConfigs(Kinema().mjcf);
  const std::vector<std::string> paths = WriteRobotConfigDraft(draft, dir);
  ASSERT_EQ(paths.size(), 2u);
  const retarget::RetargetModel model = retarget::RetargetModel::Load(paths[0], {}, Kinema().mjcf);
  EXPECT_EQ(model.targets().size(), 17u);
  EXPECT_EQ(sim::LoadSimSettings(msgs::Config::Load(paths[1], {})).robot.feet.size(), 2u);
  EXPECT_THROW(WriteRobotConfigDraft(draft, dir), DraftError);
  EXPECT_NO_THROW(WriteRobotConfigDraft(draft, dir, true));
  std::filesystem::remove_all(dir);
}

TEST(MappingDraftTest, NamesTheRobotFileInTheDraftsWhenAsked) {
  DraftOptions options;
  options.robot_mjcf = "kinema_humanoid.xml";
  options.robot_scene = "scene.xml";
  const RobotConfigDraft draft = DraftRobotConfigs(Kinema().mjcf, options);
  const msgs::Config retarget_config = msgs::Config::Parse(draft.retarget_yaml, "draft");
  EXPECT_EQ(retarget_config.GetString("robot.mjcf", ""), "kinema_humanoid.xml");
  const sim::SimSettings sim = sim::LoadSimSettings(msgs::Config::Parse(draft.sim_yaml, "draft"));
  EXPECT_EQ(sim.robot.mjcf, "kinema_humanoid.xml");
  EXPECT_EQ(sim.robot.scene, "scene.xml");
}

// A file that cannot be drafted for gives one line naming the file and the reason.
std::string ErrorOf(const std::string& path) {
  try {
    DraftRobotConfigs(path);
  } catch (const DraftError& e) {
    return e.what();
  }
  return "";
}

std::string WriteMjcf(const std::string& name, const std::string& xml) {
  const std::string path = std::string(KINEMA_BUILD_DIR) + "/" + name;
  std::ofstream(path) << xml;
  return path;
}

TEST(MappingDraftBadInputTest, OneBodyIsNotAHumanoid) {
  const std::string path =
      WriteMjcf("mapping_draft_ball.xml",
                "<mujoco model=\"ball\"><worldbody><body name=\"ball\" pos=\"0 0 1\"><freejoint/>"
                "<geom type=\"sphere\" size=\"0.1\"/></body></worldbody></mujoco>");
  const std::string error = ErrorOf(path);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("not a humanoid"), std::string::npos) << error;
  EXPECT_NE(error.find("two legs and two arms"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
}

TEST(MappingDraftBadInputTest, ALegWithoutArmsIsNotAHumanoid) {
  // Two legs on a free base, nothing above it.
  std::string legs;
  for (const std::string side : {"l", "r"}) {
    legs += "<body pos=\"0 " + std::string(side == "l" ? "0.1" : "-0.1") +
            " -0.1\"><joint name=\"" + side +
            "_hip\" axis=\"0 1 0\"/><geom type=\"capsule\" fromto=\"0 0 0 0 0 -0.4\" "
            "size=\"0.04\"/><body pos=\"0 0 -0.4\"><joint name=\"" +
            side +
            "_knee\" axis=\"0 1 0\"/><geom type=\"box\" size=\"0.1 0.04 0.02\" "
            "pos=\"0.04 0 -0.02\"/></body></body>";
  }
  const std::string path =
      WriteMjcf("mapping_draft_legs.xml",
                "<mujoco model=\"legs\"><worldbody><body pos=\"0 0 1\"><freejoint/>"
                "<geom type=\"box\" size=\"0.1 0.15 0.05\"/>" +
                    legs + "</body></worldbody></mujoco>");
  const std::string error = ErrorOf(path);
  EXPECT_NE(error.find("not a humanoid"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
}

TEST(MappingDraftBadInputTest, AMissingFileIsNamed) {
  const std::string path = std::string(KINEMA_BUILD_DIR) + "/no_such_robot.xml";
  EXPECT_EQ(ErrorOf(path), path + ": no such file");
}

TEST(MappingDraftBadInputTest, AFileMuJoCoCannotReadGivesItsErrorOnOneLine) {
  const std::string path = WriteMjcf("mapping_draft_broken.xml", "<mujoco><worldbody>");
  const std::string error = ErrorOf(path);
  EXPECT_FALSE(error.empty());
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
}

TEST(MappingDraftBadInputTest, ARobotWithoutAFloatingBaseIsNamedAsSuch) {
  const std::string path = WriteMjcf(
      "mapping_draft_fixed.xml",
      "<mujoco model=\"arm\"><worldbody><body name=\"a\"><joint name=\"j\" type=\"hinge\"/>"
      "<geom type=\"sphere\" size=\"0.1\"/></body></worldbody></mujoco>");
  const std::string error = ErrorOf(path);
  EXPECT_NE(error.find("free joint"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
}

}  // namespace
}  // namespace kinema::mapping_draft
