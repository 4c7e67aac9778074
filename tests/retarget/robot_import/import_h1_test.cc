// kinema_robot import on the Unitree H1 of MuJoCo Menagerie, which MuJoCo 2.2.2 loads as it is:
// the files are copied unchanged, the report says so, and the model is the same.
#include <gtest/gtest.h>

#include <filesystem>

#include "retarget/robot_import/robot_import.h"
#include "tests/retarget/robot_import/model_compare.h"
#include "tests/support/temp_dir.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;
using import_testing::LoadOrFail;
using import_testing::ReadText;

const std::string kH1 = std::string(KINEMA_SHARED_DIR) + "/robots/menagerie/unitree_h1";

TEST(ImportH1Test, CopiesTheFilesUnchangedAndTheModelIsTheSame) {
  kinema::testing::TempDir out("kinema_import_h1");
  ImportOptions options;
  options.mjcf_dir = kH1;
  options.out_dir = out.path() + "/h1";
  std::vector<std::string> progress;
  const ImportSummary summary =
      ImportRobot(options, [&](const std::string& line) { progress.push_back(line); });
  EXPECT_FALSE(progress.empty());

  EXPECT_EQ(summary.robot, "h1.xml");
  ASSERT_EQ(summary.scenes, std::vector<std::string>{"scene.xml"});
  ASSERT_EQ(summary.files.size(), 2u);
  for (const FileOutcome& file : summary.files) EXPECT_EQ(file.changes, 0) << file.name;
  EXPECT_TRUE(summary.changes.empty());
  EXPECT_TRUE(summary.losses.empty());
  for (const char* name : {"h1.xml", "scene.xml", "LICENSE", "README.md", "CHANGELOG.md"}) {
    EXPECT_EQ(ReadText(options.out_dir + "/" + name), ReadText(kH1 + "/" + name)) << name;
  }
  EXPECT_EQ(summary.assets.size(), 21u);
  const std::string report = ReadText(options.out_dir + "/import_report.md");
  EXPECT_NE(report.find("### h1.xml\n\nNo change needed"), std::string::npos);
  EXPECT_NE(report.find("### scene.xml\n\nNo change needed"), std::string::npos);

  for (const char* model : {"h1.xml", "scene.xml"}) {
    const UniqueModel got = LoadOrFail(options.out_dir + "/" + model);
    const UniqueModel want = LoadOrFail(kH1 + "/" + model);
    ASSERT_TRUE(got && want) << model;
    EXPECT_EQ(got->nq, 26);
    EXPECT_EQ(got->nv, 25);
    EXPECT_EQ(got->nu, 19);
    EXPECT_EQ(got->nbody, want->nbody);
    EXPECT_EQ(got->ngeom, want->ngeom);
    EXPECT_EQ(got->nkey, want->nkey);
    import_testing::ExpectSameBodies(*got, *want);
    import_testing::ExpectSameJoints(*got, *want);
    import_testing::ExpectSameForwardKinematics(*got, *want, 20, 1e-9);
  }
}

}  // namespace
}  // namespace kinema::robot_import
