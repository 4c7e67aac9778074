// kinema_robot suggest run as a program: the shipped H1 copied into a folder of its own, drafted
// into that folder (exit 0, the unsure list, both files naming the robot and its scene beside
// them, a draft kinema_retarget runs); refused without --force the second time; a missing file
// (exit 1, one line on stderr).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "tests/support/child_process.h"
#include "tests/support/temp_dir.h"

namespace kinema::mapping_draft {
namespace {

namespace fs = std::filesystem;
using std::chrono::seconds;

std::string Read(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

int Lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(SuggestProgramTest, DraftsTheH1BesideItsModel) {
  kinema::testing::TempDir dir("kinema_robot_suggest");
  const std::string robot = dir.path() + "/h1";
  const fs::path shipped = std::string(KINEMA_SOURCE_DIR) + "/assets/robots/unitree_h1";
  fs::create_directories(robot);
  for (const char* file : {"h1.xml", "scene.xml"})
    fs::copy_file(shipped / file, robot + "/" + file);
  fs::copy(shipped / "assets", robot + "/assets", fs::copy_options::recursive);

  kinema::testing::ChildProcess program(
      {KINEMA_ROBOT_BIN, "suggest", robot + "/h1.xml", "--out", robot});
  ASSERT_EQ(program.Wait(seconds(120)), 0) << program.stderr_text();
  const std::string& text = program.stdout_text();
  for (const char* expected : {"wrote ", "retarget.yaml targets.left_wrist: ", "next: "}) {
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
  }
  const std::string retarget = Read(robot + "/retarget.yaml");
  const std::string sim = Read(robot + "/sim.yaml");
  EXPECT_NE(retarget.find("mjcf: h1.xml"), std::string::npos) << retarget;
  EXPECT_NE(sim.find("scene: scene.xml"), std::string::npos) << sim;
  EXPECT_NE(retarget.find("# UNSURE:"), std::string::npos);

  // The draft runs as it is.
  kinema::testing::ChildProcess metrics(
      {KINEMA_RETARGET_BIN, "--config", robot + "/retarget.yaml", "metrics",
       std::string(KINEMA_SHARED_DIR) + "/data/clip_000000_272.npy"});
  ASSERT_EQ(metrics.Wait(seconds(120)), 0) << metrics.stderr_text();
  EXPECT_NE(metrics.stdout_text().find("position_error_mean_mm"), std::string::npos);

  kinema::testing::ChildProcess again(
      {KINEMA_ROBOT_BIN, "suggest", robot + "/h1.xml", "--out", robot});
  EXPECT_EQ(again.Wait(seconds(120)), 1);
  EXPECT_EQ(Lines(again.stderr_text()), 1) << again.stderr_text();
  EXPECT_NE(again.stderr_text().find("--force"), std::string::npos) << again.stderr_text();
}

TEST(SuggestProgramTest, AMissingFileIsOneLine) {
  kinema::testing::TempDir dir("kinema_robot_suggest");
  kinema::testing::ChildProcess program(
      {KINEMA_ROBOT_BIN, "suggest", dir.path() + "/none.xml", "--out", dir.path() + "/out"});
  EXPECT_EQ(program.Wait(seconds(60)), 1);
  EXPECT_EQ(Lines(program.stderr_text()), 1) << program.stderr_text();
  EXPECT_NE(program.stderr_text().find("kinema_robot suggest: "), std::string::npos);
  EXPECT_NE(program.stderr_text().find("none.xml"), std::string::npos);
}

}  // namespace
}  // namespace kinema::mapping_draft
