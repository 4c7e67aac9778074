// The conversions of kinema_robot import on hand-built MuJoCo 3.x models, each checked on the
// model MuJoCo 2.2.2 compiles from the output against values worked out by hand.
#include <gtest/gtest.h>

#include <filesystem>

#include "retarget/robot_import/mjcf_values.h"
#include "retarget/robot_import/robot_import.h"
#include "tests/retarget/robot_import/model_compare.h"
#include "tests/support/temp_dir.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;
using import_testing::LoadOrFail;
using import_testing::ReadText;

// A model folder (with a licence) in a temporary folder, and its import.
class Folder {
 public:
  Folder() : dir_("kinema_import_conversions") {
    fs::create_directories(source());
    Write("LICENSE", "test licence\n");
  }
  std::string source() const { return dir_.path() + "/in"; }
  std::string out() const { return dir_.path() + "/out"; }
  void Write(const std::string& name, const std::string& text) const {
    fs::create_directories(fs::path(source() + "/" + name).parent_path());
    std::ofstream(source() + "/" + name) << text;
  }
  ImportSummary Import() const {
    ImportOptions options;
    options.mjcf_dir = source();
    options.out_dir = out();
    return ImportRobot(options);
  }

 private:
  kinema::testing::TempDir dir_;
};

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

bool AnyLoss(const ImportSummary& s, const std::string& what) {
  for (const Loss& loss : s.losses) {
    if (Contains(loss.what, what) || Contains(loss.effect, what)) return true;
  }
  return false;
}

int Actuator(const mjModel& m, const char* name) { return mj_name2id(&m, mjOBJ_ACTUATOR, name); }

TEST(MjcfValuesTest, FormatsShortestExactDecimalsAndReadsListsStrictly) {
  EXPECT_EQ(FormatNumber(500), "500");
  EXPECT_EQ(FormatNumber(-0.0), "0");
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(-2.5307), "-2.5307");
  EXPECT_EQ(FormatNumber(1e-20), "1e-20");
  for (double v : {-43.01068275990197, 1.0 / 3, 6.02e23, -1e-7}) {
    EXPECT_EQ(std::stod(FormatNumber(v)), v) << FormatNumber(v);
  }
  EXPECT_EQ(ParseNumbers("\n 1 2\t3 \n"), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(ParseNumbers(""), std::vector<double>{});
  EXPECT_FALSE(ParseNumbers("1 two"));
  EXPECT_EQ(CollapseWhitespace("\n  0 0 0.79\n  1 0 0 0\n  "), "0 0 0.79 1 0 0 0");
}

// One hinge about y through the body's centre of mass: M0 = I_yy + armature = 0.2 + 0.05.
const char* const kPendulumBody = R"(
    <body name="link" pos="0 0 1" childclass="arm">
      <joint name="hinge" type="hinge" axis="0 1 0" range="-1 2"/>
      <inertial pos="0 0 0" mass="2" diaginertia="0.1 0.2 0.3"/>
      <body name="tip" pos="0 0 -0.5">
        <joint name="idle" type="hinge" axis="0 1 0" range="-1 1"/>
        <inertial pos="0 0 0" mass="1e-3" diaginertia="1e-6 1e-6 1e-6"/>
      </body>
    </body>)";

TEST(ActuatorConversionTest, DampratioThroughClassChainAndChildclassBecomesKv) {
  Folder folder;
  folder.Write("robot.xml", std::string(R"(<mujoco>
  <default>
    <position kp="100"/>
    <default class="arm">
      <joint armature="0.05"/>
      <position dampratio="0.5"/>
    </default>
  </default>
  <worldbody>)") + kPendulumBody +
                                R"(
  </worldbody>
  <actuator>
    <position name="direct" class="arm" joint="hinge"/>
    <position name="geared" class="arm" joint="hinge" gear="2"/>
    <general name="general" class="arm" joint="hinge"/>
    <motor name="motor" class="arm" joint="hinge"/>
  </actuator>
</mujoco>)");
  const ImportSummary summary = folder.Import();
  const UniqueModel m = LoadOrFail(folder.out() + "/robot.xml");
  ASSERT_TRUE(m);
  // Point mass of the tip below the hinge adds 1e-3·0.5² + 1e-6 to M0.
  const double m0 = 0.2 + 0.05 + 1e-3 * 0.25 + 1e-6;
  const double kv = 0.5 * 2 * std::sqrt(100 * m0);
  const int direct = Actuator(*m, "direct"), geared = Actuator(*m, "geared");
  EXPECT_DOUBLE_EQ(m->actuator_gainprm[direct * mjNGAIN], 100);
  EXPECT_DOUBLE_EQ(m->actuator_biasprm[direct * mjNBIAS + 1], -100);
  EXPECT_NEAR(m->actuator_biasprm[direct * mjNBIAS + 2], -kv, 1e-12 * kv);
  // Reflected inertia through gear 2: M0 / 2².
  EXPECT_NEAR(m->actuator_biasprm[geared * mjNBIAS + 2], -0.5 * 2 * std::sqrt(100 * m0 / 4),
              1e-12 * kv);
  // A <general> of the class inherits the damping ratio in MuJoCo 3 as well.
  EXPECT_NEAR(m->actuator_biasprm[Actuator(*m, "general") * mjNBIAS + 2], -kv, 1e-12 * kv);
  // A <motor> is a motor: gain 1, no bias.
  EXPECT_EQ(m->actuator_biastype[Actuator(*m, "motor")], mjBIAS_NONE);
  EXPECT_DOUBLE_EQ(m->actuator_gainprm[Actuator(*m, "motor") * mjNGAIN], 1);
  EXPECT_EQ(summary.verified.at(0).actuators_matching, 4);
  EXPECT_TRUE(summary.losses.empty());
}

TEST(ActuatorConversionTest, InheritrangeScalesTheTargetRangeAboutItsMiddle) {
  Folder folder;
  folder.Write("robot.xml", std::string(R"(<mujoco>
  <default><default class="arm"/></default>
  <worldbody>)") + kPendulumBody +
                                R"(
  </worldbody>
  <actuator>
    <position name="half" joint="hinge" kp="10" inheritrange="0.5"/>
    <position name="whole" joint="hinge" kp="10" kv="2" inheritrange="1"/>
    <position name="filtered" joint="idle" kp="10" timeconst="0.1"/>
    <intvelocity name="integrated" joint="idle" kp="5" inheritrange="1"/>
  </actuator>
</mujoco>)");
  const ImportSummary summary = folder.Import();
  const UniqueModel m = LoadOrFail(folder.out() + "/robot.xml");
  ASSERT_TRUE(m);
  const int half = Actuator(*m, "half"), whole = Actuator(*m, "whole");
  // The range [-1, 2] is in degrees (MJCF's default angle unit); the control range is in the
  // compiled unit, radians, as MuJoCo 3 inherits it: middle 0.5°, half-width 1.5°.
  const double degree = M_PI / 180;
  EXPECT_NEAR(m->actuator_ctrlrange[2 * half], (0.5 - 0.75) * degree, 1e-15);
  EXPECT_NEAR(m->actuator_ctrlrange[2 * half + 1], (0.5 + 0.75) * degree, 1e-15);
  EXPECT_EQ(m->actuator_ctrllimited[half], 1);
  const int hinge = mj_name2id(m.get(), mjOBJ_JOINT, "hinge");
  EXPECT_EQ(m->actuator_ctrlrange[2 * whole], m->jnt_range[2 * hinge]);
  EXPECT_EQ(m->actuator_ctrlrange[2 * whole + 1], m->jnt_range[2 * hinge + 1]);
  EXPECT_DOUBLE_EQ(m->actuator_biasprm[whole * mjNBIAS + 2], -2);
  const int filtered = Actuator(*m, "filtered");
  EXPECT_EQ(m->actuator_dyntype[filtered], mjDYN_FILTER);
  EXPECT_DOUBLE_EQ(m->actuator_dynprm[filtered * mjNDYN], 0.1);
  EXPECT_TRUE(AnyLoss(summary, "not exactly"));
  const int integrated = Actuator(*m, "integrated");
  EXPECT_EQ(m->actuator_dyntype[integrated], mjDYN_INTEGRATOR);
  EXPECT_EQ(m->actuator_actlimited[integrated], 1);
  EXPECT_NEAR(m->actuator_actrange[2 * integrated], -degree, 1e-15);
  EXPECT_NEAR(m->actuator_actrange[2 * integrated + 1], degree, 1e-15);
  EXPECT_DOUBLE_EQ(m->actuator_biasprm[integrated * mjNBIAS + 1], -5);
  EXPECT_EQ(summary.verified.at(0).actuators_matching, 4);
}

TEST(ActuatorConversionTest, ActuatorForceRangeMovesToTheOneActuatorOfItsJoint) {
  Folder folder;
  folder.Write("robot.xml", R"(<mujoco>
  <compiler autolimits="true"/>
  <default>
    <default class="limited"><joint actuatorfrcrange="-10 10"/></default>
  </default>
  <worldbody>
    <body name="a">
      <joint name="geared" class="limited" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
      <body name="b">
        <joint name="own" type="slide" axis="1 0 0" actuatorfrcrange="-4 6"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <body name="c">
          <joint name="shared" class="limited" type="hinge" axis="1 0 0"/>
          <joint name="unactuated" class="limited" type="hinge" axis="0 0 1"/>
          <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="geared" joint="geared" gear="2"/>
    <motor name="own" joint="own" forcerange="-3 8"/>
    <motor name="shared1" joint="shared"/>
    <motor name="shared2" joint="shared"/>
  </actuator>
</mujoco>)");
  const ImportSummary summary = folder.Import();
  const UniqueModel m = LoadOrFail(folder.out() + "/robot.xml");
  ASSERT_TRUE(m);
  const int geared = Actuator(*m, "geared"), own = Actuator(*m, "own");
  EXPECT_EQ(m->actuator_forcelimited[geared], 1);
  EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * geared], -5);  // -10 N·m / gear 2
  EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * geared + 1], 5);
  EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * own], -3);  // within its own [-3, 8]
  EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * own + 1], 6);
  EXPECT_EQ(m->actuator_forcelimited[Actuator(*m, "shared1")], 0);
  EXPECT_TRUE(AnyLoss(summary, "2 actuators act on this joint"));
  bool unactuated_reported = false;
  for (const Change& c : summary.changes) {
    unactuated_reported = unactuated_reported || (Contains(c.element, "unactuated") &&
                                                  Contains(c.why, "no actuator acts"));
  }
  EXPECT_TRUE(unactuated_reported);
  EXPECT_EQ(summary.losses.size(), 1u);
}

TEST(KeyframeTest, CollapsesValuesEndingInWhitespaceAndRepairsOrDropsWrongSizes) {
  Folder folder;
  folder.Write("robot.xml", R"(<mujoco>
  <compiler autolimits="true"/>
  <worldbody>
    <body name="a"><joint name="j" type="hinge" range="-1 1"/><geom size="0.1"/></body>
  </worldbody>
  <actuator><motor name="m" joint="j"/></actuator>
  <keyframe>
    <key name="multiline" qpos="
      0.5
      " ctrl="0.25 "/>
    <key name="bad_ctrl" qpos="0.1" ctrl="1 2 3"/>
    <key name="bad_qpos" qpos="0.1 0.2"/>
  </keyframe>
</mujoco>)");
  const ImportSummary summary = folder.Import();
  const UniqueModel m = LoadOrFail(folder.out() + "/robot.xml");
  ASSERT_TRUE(m);
  ASSERT_EQ(m->nkey, 2);
  EXPECT_DOUBLE_EQ(m->key_qpos[0], 0.5);
  EXPECT_DOUBLE_EQ(m->key_ctrl[0], 0.25);
  EXPECT_DOUBLE_EQ(m->key_qpos[1], 0.1);
  EXPECT_DOUBLE_EQ(m->key_ctrl[1], 0);  // the wrong-size ctrl dropped: zeros
  EXPECT_TRUE(AnyLoss(summary, "ctrl has 3 values, the model 1"));
  EXPECT_TRUE(AnyLoss(summary, "qpos has 2 values, the model 1"));
  EXPECT_TRUE(Contains(ReadText(folder.out() + "/robot.xml"), "qpos=\"0.5\""));
}

TEST(SyntaxConversionTest, ConvertsWhatHasAnEquivalentAndReportsTheRest) {
  Folder folder;
  folder.Write("meshes/box.obj",
               "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  folder.Write("robot.xml", R"(<mujoco>
  <compiler autolimits="true" assetdir="meshes" alignfree="false"/>
  <option integrator="implicitfast" ccd_iterations="30" ls_iterations="20">
    <flag eulerdamp="enable"/>
  </option>
  <asset><mesh name="box" file="box.obj" maxhullvert="8"/></asset>
  <worldbody>
    <light name="sun" type="directional" dir="0 0 -1"/>
    <camera name="eye" pos="1 0 1" sensorsize="0.02 0.015" focal="0.01 0.01"/>
    <body name="a" gravcomp="1">
      <freejoint/>
      <geom type="mesh" mesh="box" rgba="1 0 0 1 "/>
    </body>
  </worldbody>
</mujoco>)");
  const ImportSummary summary = folder.Import();
  const UniqueModel m = LoadOrFail(folder.out() + "/robot.xml");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->opt.integrator, mjINT_IMPLICIT);
  EXPECT_EQ(m->opt.mpr_iterations, 30);
  EXPECT_EQ(m->light_directional[0], 1);
  // fovy = 2·atan(0.015 / (2·0.01)) in degrees.
  EXPECT_NEAR(m->cam_fovy[0], 2 * std::atan(0.75) * 180 / M_PI, 1e-12);
  EXPECT_FLOAT_EQ(m->geom_rgba[3], 1);
  EXPECT_TRUE(fs::is_regular_file(folder.out() + "/meshes/box.obj"));
  EXPECT_TRUE(AnyLoss(summary, "gravcomp"));
  EXPECT_TRUE(AnyLoss(summary, "ls_iterations"));
  EXPECT_TRUE(AnyLoss(summary, "maxhullvert"));
  EXPECT_FALSE(AnyLoss(summary, "eulerdamp"));  // "enable" is what 2.2.2 does anyway
  EXPECT_FALSE(AnyLoss(summary, "alignfree"));
}

TEST(FallbackTest, DropsWhatTheLoaderStillRejectsAndSaysSo) {
  Folder folder;
  folder.Write("robot.xml", R"(<mujoco>
  <compiler autolimits="true"/>
  <deformable/>
  <worldbody>
    <body name="a">
      <joint type="hinge" sleeppolicy="never"/>
      <geom size="0.1" sleeppolicy="never"/>
      <geom size="0.1" type="sdf"/>
    </body>
  </worldbody>
</mujoco>)");
  const ImportSummary summary = folder.Import();
  const UniqueModel m = LoadOrFail(folder.out() + "/robot.xml");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->ngeom, 2);
  const std::string report = ReadText(folder.out() + "/import_report.md");
  EXPECT_TRUE(Contains(
      report, "`sleeppolicy=\"never\" dropped` | dropped: not expressible in MuJoCo 2.2.2"));
  EXPECT_TRUE(
      Contains(report, "`<deformable> dropped` | dropped: not expressible in MuJoCo 2.2.2"));
  EXPECT_TRUE(Contains(report, "`type=\"sdf\" dropped`"));
  EXPECT_EQ(summary.losses.size(), 4u);  // the joint's and geom's sleeppolicy, deformable, sdf
}

TEST(FallbackTest, GivesUpWithTheLoadersMessageForACompileError) {
  Folder folder;
  folder.Write("robot.xml", R"(<mujoco>
  <worldbody><body name="a"><joint type="hinge"/><geom size="0.1"/></body></worldbody>
  <actuator><motor joint="no_such_joint"/></actuator>
</mujoco>)");
  try {
    folder.Import();
    FAIL() << "no error";
  } catch (const ImportError& e) {
    EXPECT_TRUE(Contains(e.what(), "robot.xml does not load in MuJoCo 2.2.2 after conversion"))
        << e.what();
    EXPECT_TRUE(Contains(e.what(), "no_such_joint")) << e.what();
  }
  EXPECT_FALSE(fs::exists(folder.out()));  // the import made it, the failure removed it
}

TEST(SyntaxConversionTest, ABodyTreeElementWithoutEquivalentIsAnErrorNamingItsLine) {
  Folder folder;
  folder.Write("robot.xml", R"(<mujoco>
  <worldbody>
    <frame pos="0 0 1">
      <body name="a"><geom size="0.1"/></body>
    </frame>
  </worldbody>
</mujoco>)");
  try {
    folder.Import();
    FAIL() << "no error";
  } catch (const ImportError& e) {
    EXPECT_TRUE(Contains(e.what(), "robot.xml line 3: <frame>")) << e.what();
  }
}

TEST(IncludeTest, ConvertsEveryIncludedFileKeepingTheirNames) {
  Folder folder;
  folder.Write("scene.xml", R"(<mujoco model="scene">
  <include file="robot.xml"/>
  <worldbody><geom name="floor" type="plane" size="0 0 0.05"/></worldbody>
</mujoco>)");
  folder.Write("robot.xml", std::string(R"(<mujoco model="robot">
  <default><default class="arm"><position kp="50" dampratio="1"/></default></default>
  <worldbody>)") + kPendulumBody +
                                R"(
  </worldbody>
  <include file="actuators.xml"/>
</mujoco>)");
  folder.Write("actuators.xml", R"(<mujoco>
  <actuator><position name="servo" class="arm" joint="hinge"/></actuator>
</mujoco>)");
  const ImportSummary summary = folder.Import();
  EXPECT_EQ(summary.robot, "robot.xml");
  ASSERT_EQ(summary.files.size(), 3u);
  for (const char* name : {"scene.xml", "robot.xml", "actuators.xml"}) {
    EXPECT_TRUE(fs::is_regular_file(folder.out() + "/" + name)) << name;
  }
  EXPECT_TRUE(Contains(ReadText(folder.out() + "/scene.xml"), "<include file=\"robot.xml\"/>"));
  EXPECT_TRUE(Contains(ReadText(folder.out() + "/actuators.xml"), "<general"));
  const UniqueModel scene = LoadOrFail(folder.out() + "/scene.xml");
  ASSERT_TRUE(scene);
  const double m0 = 0.2 + 1e-3 * 0.25 + 1e-6;  // no armature in this class
  EXPECT_NEAR(scene->actuator_biasprm[2], -2 * std::sqrt(50 * m0), 1e-12);
}

}  // namespace
}  // namespace kinema::robot_import
