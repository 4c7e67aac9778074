// kinema_robot import on the Unitree G1 of MuJoCo Menagerie (shared/robots/unitree_g1/upstream/,
// meshes and licence beside it): the result must be the hand conversion g1_mj222.xml, whose
// edits the folder's README lists: the same kinematics, masses, inertias and PD servos.
#include <gtest/gtest.h>

#include <filesystem>

#include "retarget/robot_import/robot_import.h"
#include "tests/retarget/robot_import/model_compare.h"
#include "tests/support/temp_dir.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;
using import_testing::ExpectSameBodies;
using import_testing::ExpectSameForwardKinematics;
using import_testing::ExpectSameJoints;
using import_testing::LoadOrFail;
using import_testing::ReadText;

const std::string kG1 = std::string(KINEMA_SHARED_DIR) + "/robots/unitree_g1";

// One import for the whole suite (it copies every mesh).
class ImportG1Test : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = new kinema::testing::TempDir("kinema_import_g1");
    ImportOptions options;
    options.mjcf_dir = kG1 + "/upstream";
    options.meshes_dir = kG1 + "/assets";
    options.licence = kG1 + "/LICENSE";
    options.out_dir = out_->path() + "/g1";
    summary_ = new ImportSummary(ImportRobot(options));
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete out_;
  }
  static std::string Out(const std::string& name) { return out_->path() + "/g1/" + name; }

  static kinema::testing::TempDir* out_;
  static ImportSummary* summary_;
};
kinema::testing::TempDir* ImportG1Test::out_ = nullptr;
ImportSummary* ImportG1Test::summary_ = nullptr;

TEST_F(ImportG1Test, WritesTheSourceFileNamesMeshesAndLicence) {
  EXPECT_EQ(summary_->robot, "g1.xml");
  ASSERT_EQ(summary_->scenes, std::vector<std::string>{"scene.xml"});
  EXPECT_TRUE(fs::is_regular_file(Out("g1.xml")));
  EXPECT_TRUE(fs::is_regular_file(Out("scene.xml")));
  EXPECT_EQ(ReadText(Out("LICENSE")), ReadText(kG1 + "/LICENSE"));
  EXPECT_TRUE(fs::is_regular_file(Out("README.upstream.md")));
  // Exactly the 35 meshes g1.xml references, in its meshdir.
  int meshes = 0;
  for (const auto& entry : fs::directory_iterator(Out("assets"))) {
    ++meshes;
    EXPECT_EQ(ReadText(entry.path().string()),
              ReadText(kG1 + "/assets/" + entry.path().filename().string()));
  }
  EXPECT_EQ(meshes, 35);
  EXPECT_EQ(summary_->assets.size(), 35u);
  // The scene still includes the robot by its own name, and needed no change.
  EXPECT_EQ(ReadText(Out("scene.xml")), ReadText(kG1 + "/upstream/scene.xml"));
}

TEST_F(ImportG1Test, MatchesTheHandConversionBodyByBody) {
  const UniqueModel got = LoadOrFail(Out("g1.xml"));
  const UniqueModel want = LoadOrFail(kG1 + "/g1_mj222.xml");
  ASSERT_TRUE(got && want);
  EXPECT_EQ(got->nq, want->nq);
  EXPECT_EQ(got->nv, want->nv);
  EXPECT_EQ(got->nu, want->nu);
  EXPECT_EQ(got->nq, 36);
  EXPECT_EQ(got->nu, 29);
  EXPECT_EQ(got->nkey, 1);
  EXPECT_EQ(got->opt.integrator, want->opt.integrator);
  ExpectSameBodies(*got, *want);
  ExpectSameJoints(*got, *want);
  for (int i = 0; i < want->nq; ++i) EXPECT_DOUBLE_EQ(got->key_qpos[i], want->key_qpos[i]);
  for (int i = 0; i < want->nu; ++i) EXPECT_DOUBLE_EQ(got->key_ctrl[i], want->key_ctrl[i]);
}

TEST_F(ImportG1Test, HasTheSameForwardKinematicsAt20RandomPoses) {
  const UniqueModel got = LoadOrFail(Out("g1.xml"));
  const UniqueModel want = LoadOrFail(kG1 + "/g1_mj222.xml");
  ASSERT_TRUE(got && want);
  ExpectSameForwardKinematics(*got, *want, 20, 1e-9);
}

// The PD law ctrl -> force: kp, kv, control and force ranges. The hand conversion wrote kv with
// six significant digits, so against it kv agrees to half a unit in the sixth digit (5e-6
// relative); against the rule itself (dampratio·2·sqrt(kp·M0_ii), M0 of the hand-converted
// model at qpos0) it agrees to 1e-12.
TEST_F(ImportG1Test, HasTheSamePdServos) {
  const UniqueModel got = LoadOrFail(Out("g1.xml"));
  const UniqueModel want = LoadOrFail(kG1 + "/g1_mj222.xml");
  ASSERT_TRUE(got && want);
  mjData* data = mj_makeData(want.get());
  mj_forward(want.get(), data);
  std::vector<mjtNum> inertia(static_cast<size_t>(want->nv) * want->nv);
  mj_fullM(want.get(), inertia.data(), data->qM);
  for (int a = 0; a < want->nu; ++a) {
    const char* name = mj_id2name(want.get(), mjOBJ_ACTUATOR, a);
    const int g = mj_name2id(got.get(), mjOBJ_ACTUATOR, name);
    ASSERT_GE(g, 0) << name;
    EXPECT_EQ(got->actuator_gaintype[g], want->actuator_gaintype[a]) << name;
    EXPECT_EQ(got->actuator_biastype[g], want->actuator_biastype[a]) << name;
    EXPECT_EQ(got->actuator_dyntype[g], want->actuator_dyntype[a]) << name;
    EXPECT_EQ(got->actuator_trnid[2 * g], want->actuator_trnid[2 * a]) << name;
    EXPECT_DOUBLE_EQ(got->actuator_gainprm[g * mjNGAIN], want->actuator_gainprm[a * mjNGAIN]);
    EXPECT_DOUBLE_EQ(got->actuator_biasprm[g * mjNBIAS], want->actuator_biasprm[a * mjNBIAS]);
    EXPECT_DOUBLE_EQ(got->actuator_biasprm[g * mjNBIAS + 1],
                     want->actuator_biasprm[a * mjNBIAS + 1]);
    const double kv = -got->actuator_biasprm[g * mjNBIAS + 2];
    const double kv_hand = -want->actuator_biasprm[a * mjNBIAS + 2];
    EXPECT_NEAR(kv, kv_hand, 5e-6 * kv_hand) << name;
    const int dof = want->jnt_dofadr[want->actuator_trnid[2 * a]];
    const double kp = want->actuator_gainprm[a * mjNGAIN];
    const double kv_rule =
        1.0 * 2 * std::sqrt(kp * inertia[static_cast<size_t>(dof) * want->nv + dof]);
    EXPECT_NEAR(kv, kv_rule, 1e-12 * kv_rule) << name;
    EXPECT_EQ(got->actuator_ctrllimited[g], 1) << name;
    EXPECT_EQ(got->actuator_forcelimited[g], 1) << name;
    for (int k = 0; k < 2; ++k) {
      EXPECT_DOUBLE_EQ(got->actuator_ctrlrange[2 * g + k], want->actuator_ctrlrange[2 * a + k]);
      EXPECT_DOUBLE_EQ(got->actuator_forcerange[2 * g + k], want->actuator_forcerange[2 * a + k]);
    }
  }
  mj_deleteData(data);
}

TEST_F(ImportG1Test, TheSceneLoadsLikeTheHandConvertedScene) {
  const UniqueModel got = LoadOrFail(Out("scene.xml"));
  const UniqueModel want = LoadOrFail(kG1 + "/scene_mj222.xml");
  ASSERT_TRUE(got && want);
  EXPECT_EQ(got->nbody, want->nbody);
  EXPECT_EQ(got->ngeom, want->ngeom);
  EXPECT_EQ(got->nu, want->nu);
  ExpectSameForwardKinematics(*got, *want, 5, 1e-9);
}

TEST_F(ImportG1Test, ReportsEveryEditTheReadmeLists) {
  const std::string report = ReadText(Out("import_report.md"));
  for (const char* expected :
       {"autolimits=\"true\" added", "integrator=\"implicitfast\" → integrator=\"implicit\"",
        "<position kp=\"500\" dampratio=\"1\" inheritrange=\"1\">",
        "actuatorfrcrange=\"-88 88\" dropped", "qpos on one line", "ctrl on one line",
        "kv = dampratio·2·√(kp·m)", "No change needed",
        "| `g1.xml` | yes | 36 | 35 | 29 | 31 | 33.341 | 29 of 29 |",
        "Nothing: every attribute and element has its MuJoCo 2.2.2 equivalent."}) {
    EXPECT_NE(report.find(expected), std::string::npos) << expected;
  }
  EXPECT_TRUE(summary_->losses.empty());
  ASSERT_EQ(summary_->verified.size(), 2u);
  EXPECT_EQ(summary_->verified[0].actuators_matching, 29);
  EXPECT_NEAR(summary_->verified[0].figures.mass, 33.341, 5e-4);
}

}  // namespace
}  // namespace kinema::robot_import
