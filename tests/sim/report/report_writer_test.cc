#include "sim/report/report_writer.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

bool Exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && st.st_size > 0;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Small pictures keep this fast with software rendering.
const std::vector<std::string> kSmall = {"render.width=96",        "render.height=72",
                                         "render.tile_width=96",   "render.tile_height=72",
                                         "render.sheet_columns=3", "render.sheet_rows=1",
                                         "render.video_fps=5",     "render.msaa_samples=0"};

TEST(ReportWriterTest, WritesEveryFileOfAReport) {
  const SimRobot robot = testing::LoadG1(kSmall);
  const ValidationResult result = testing::ValidateFrames(robot, testing::StandMotion(robot, 1.0));
  const Verdict verdict = Judge(result, robot.settings().checks);
  const std::string dir = "/tmp/kinema_report_writer_test_" + std::to_string(getpid()) + "/a/b";
  const ReportFiles files = WriteReport(result, verdict, robot, dir, nullptr);
  EXPECT_EQ(files.contact_sheet, "contact_sheet.png");
  EXPECT_EQ(files.video, "motion.mp4");
  EXPECT_EQ(files.plots, (std::vector<std::string>{"plot_kinematics.png", "plot_dynamics.png",
                                                   "plot_physics.png"}));
  for (const char* name : {"report.json", "report.md", "contact_sheet.png", "motion.mp4",
                           "plot_kinematics.png", "plot_physics.png"}) {
    EXPECT_TRUE(Exists(dir + "/" + name)) << name;
  }
  const Image sheet = ReadPng(dir + "/contact_sheet.png");
  EXPECT_EQ(sheet.width(), 3 * 96 + 4 * 4);
  const nlohmann::json j = nlohmann::json::parse(ReadAll(dir + "/report.json"));
  EXPECT_EQ(j["passed"], true);
  EXPECT_EQ(j["files"]["video"], "motion.mp4");
  EXPECT_NE(ReadAll(dir + "/report.md").find("(motion.mp4)"), std::string::npos);
  std::system(("rm -rf /tmp/kinema_report_writer_test_" + std::to_string(getpid())).c_str());
}

TEST(ReportWriterTest, GifWhenAskedAndNoPicturesWhenOff) {
  std::vector<std::string> gif = kSmall;
  gif.push_back("render.video=gif");
  const SimRobot robot = testing::LoadG1(gif);
  const ValidationResult result = testing::ValidateFrames(robot, testing::StandMotion(robot, 0.5));
  const Verdict verdict = Judge(result, robot.settings().checks);
  const std::string dir = "/tmp/kinema_report_writer_gif_" + std::to_string(getpid());
  Renderer renderer(robot.model(), robot.settings().render, 96, 72);
  EXPECT_EQ(WriteReport(result, verdict, robot, dir, &renderer).video, "motion.gif");
  EXPECT_EQ(ReadAll(dir + "/motion.gif").substr(0, 6), "GIF89a");
  const ReportFiles none = WriteReport(result, verdict, robot, dir + "/none", nullptr, "no EGL");
  EXPECT_TRUE(none.contact_sheet.empty());
  ASSERT_EQ(none.notes.size(), 1u);
  EXPECT_NE(ReadAll(dir + "/none/report.md").find("no EGL"), std::string::npos);
  std::system(("rm -rf " + dir).c_str());
}

TEST(ReportWriterTest, PlotsShowThePhysicsAndTheFalls) {
  const SimRobot robot = testing::LoadG1(kSmall);
  const ValidationResult result = testing::ValidateFrames(robot, testing::FloatingMotion(robot));
  const Image plot = DrawPhysicsPlot(result, robot.settings());
  int red = 0;
  for (int y = 0; y < plot.height(); ++y) {
    for (int x = 0; x < plot.width(); ++x) red += plot.At(x, y) == Rgb{214, 39, 40};
  }
  EXPECT_GT(red, 400);  // fall markers through every panel, and the thresholds
  const Image kinematics = DrawKinematicsPlot(result, robot.settings());
  EXPECT_GT(kinematics.height(), 500);
}

}  // namespace
}  // namespace kinema::sim
