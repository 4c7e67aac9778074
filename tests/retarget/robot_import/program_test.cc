// kinema_robot import run as a program: the G1 of MuJoCo Menagerie end to end (exit 0, progress
// and summary on stdout, the converted files), and bad input (exit 1, one line on stderr).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "tests/retarget/robot_import/model_compare.h"
#include "tests/support/child_process.h"
#include "tests/support/temp_dir.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;
using std::chrono::seconds;

const std::string kG1 = std::string(KINEMA_SHARED_DIR) + "/robots/unitree_g1";

TEST(RobotProgramTest, ImportsTheG1EndToEnd) {
  kinema::testing::TempDir dir("kinema_robot_program");
  const std::string out = dir.path() + "/g1";
  kinema::testing::ChildProcess program({KINEMA_ROBOT_BIN, "import", kG1 + "/upstream", out,
                                         "--meshes", kG1 + "/assets", "--licence",
                                         kG1 + "/LICENSE"});
  ASSERT_EQ(program.Wait(seconds(120)), 0) << program.stderr_text();
  const std::string& text = program.stdout_text();
  for (const char* expected :
       {"robot g1.xml, scene scene.xml", "g1.xml (robot): ", "scene.xml (scene): no change needed",
        "copied 35 meshes", "not carried over: nothing",
        "loads in MuJoCo 2.2.2: g1.xml nq=36 nv=35 nu=29 nbody=31 mass=33.341 kg",
        "import_report.md"}) {
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
  }
  EXPECT_TRUE(program.stderr_text().empty()) << program.stderr_text();
  const UniqueModel robot = import_testing::LoadOrFail(out + "/g1.xml");
  const UniqueModel scene = import_testing::LoadOrFail(out + "/scene.xml");
  ASSERT_TRUE(robot && scene);
  EXPECT_EQ(robot->nu, 29);
  EXPECT_TRUE(fs::is_regular_file(out + "/import_report.md"));

  // Again into the same folder: refused without --force, done with it.
  kinema::testing::ChildProcess again({KINEMA_ROBOT_BIN, "import", kG1 + "/upstream", out,
                                       "--meshes", kG1 + "/assets", "--licence", kG1 + "/LICENSE"});
  EXPECT_EQ(again.Wait(seconds(60)), 1);
  EXPECT_EQ(again.stderr_text(), "kinema_robot import: output folder " + out +
                                     " exists and is not empty: give --force to write into it\n");
  kinema::testing::ChildProcess forced({KINEMA_ROBOT_BIN, "import", kG1 + "/upstream", out,
                                        "--meshes", kG1 + "/assets", "--licence", kG1 + "/LICENSE",
                                        "--force"});
  EXPECT_EQ(forced.Wait(seconds(120)), 0) << forced.stderr_text();
}

TEST(RobotProgramTest, BadInputIsOneLineAndExitStatusOne) {
  kinema::testing::TempDir dir("kinema_robot_program");
  kinema::testing::ChildProcess missing(
      {KINEMA_ROBOT_BIN, "import", dir.path() + "/nothing", dir.path() + "/out"});
  EXPECT_EQ(missing.Wait(seconds(30)), 1);
  EXPECT_EQ(missing.stderr_text(),
            "kinema_robot import: MJCF_DIR " + dir.path() + "/nothing does not exist\n");
  // The G1 without --meshes: its upstream folder has no meshes.
  kinema::testing::ChildProcess no_meshes(
      {KINEMA_ROBOT_BIN, "import", kG1 + "/upstream", dir.path() + "/out"});
  EXPECT_EQ(no_meshes.Wait(seconds(30)), 1);
  EXPECT_NE(no_meshes.stderr_text().find("--meshes DIR"), std::string::npos)
      << no_meshes.stderr_text();
  EXPECT_FALSE(fs::exists(dir.path() + "/out"));
  // A bad command line is CLI11's message and status 2.
  kinema::testing::ChildProcess usage({KINEMA_ROBOT_BIN, "import"});
  EXPECT_EQ(usage.Wait(seconds(30)), 2);
  kinema::testing::ChildProcess help({KINEMA_ROBOT_BIN, "import", "--help"});
  EXPECT_EQ(help.Wait(seconds(30)), 0);
  EXPECT_NE(help.stdout_text().find("--meshes"), std::string::npos);
}

}  // namespace
}  // namespace kinema::robot_import
