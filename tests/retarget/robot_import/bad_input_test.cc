// kinema_robot import on bad input: each case is an ImportError whose message says what was wrong
// and, where there is one, the option that fixes it; nothing crashes and no half-written output
// folder is left behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "retarget/robot_import/robot_import.h"
#include "tests/support/temp_dir.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;

constexpr char kRobot[] = R"(<mujoco>
  <compiler meshdir="assets"/>
  <asset><mesh name="part" file="part.stl"/></asset>
  <worldbody><body name="a"><freejoint/><geom type="mesh" mesh="part"/></body></worldbody>
</mujoco>
)";

class BadInputTest : public ::testing::Test {
 protected:
  BadInputTest() : dir_("kinema_import_bad_input") {}
  std::string Path(const std::string& name) const { return dir_.path() + "/" + name; }
  void Write(const std::string& name, const std::string& text) const {
    fs::create_directories(fs::path(Path(name)).parent_path());
    std::ofstream(Path(name)) << text;
  }
  // The message of the ImportError ImportRobot throws ("" when it succeeds).
  std::string ErrorOf(const ImportOptions& options) const {
    try {
      ImportRobot(options);
    } catch (const ImportError& e) {
      return e.what();
    }
    return "";
  }
  ImportOptions Options() const {
    ImportOptions options;
    options.mjcf_dir = Path("in");
    options.out_dir = Path("out");
    return options;
  }

  kinema::testing::TempDir dir_;
};

#define EXPECT_CONTAINS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "message: " << (text)

TEST_F(BadInputTest, MissingOrWrongFolders) {
  ImportOptions options = Options();
  EXPECT_CONTAINS(ErrorOf(options), "MJCF_DIR " + Path("in") + " does not exist");
  Write("in", "a file, not a folder");
  EXPECT_CONTAINS(ErrorOf(options), "is not a folder");
  fs::remove(Path("in"));
  fs::create_directories(Path("in"));
  EXPECT_CONTAINS(ErrorOf(options), "no .xml file in");
  Write("in/robot.xml", kRobot);
  options.meshes_dir = Path("nowhere");
  EXPECT_CONTAINS(ErrorOf(options), "--meshes " + Path("nowhere") + ": no such folder");
  options = Options();
  options.out_dir = options.mjcf_dir;
  EXPECT_CONTAINS(ErrorOf(options), "is the model folder");
}

TEST_F(BadInputTest, XmlThatDoesNotParseNamesFileAndLine) {
  Write("in/robot.xml", "<mujoco>\n  <worldbody>\n    <body>\n  </worldbody>\n</mujoco>\n");
  const std::string error = ErrorOf(Options());
  EXPECT_CONTAINS(error, "robot.xml line ");
  EXPECT_CONTAINS(error, "the XML does not parse");
  EXPECT_FALSE(fs::exists(Path("out")));
  Write("in/robot.xml", "<robot name=\"urdf\"/>\n");
  EXPECT_CONTAINS(ErrorOf(Options()), "not an MJCF file");
}

TEST_F(BadInputTest, OutputFolderThatHoldsFilesNeedsForce) {
  Write("in/robot.xml", kRobot);
  Write("in/assets/part.stl", "");
  Write("in/LICENSE", "licence");
  Write("out/old.txt", "something");
  ImportOptions options = Options();
  EXPECT_CONTAINS(ErrorOf(options), "exists and is not empty: give --force");
  EXPECT_TRUE(fs::exists(Path("out/old.txt")));  // an existing folder is never removed
}

TEST_F(BadInputTest, MissingMeshNamesTheFileAndMeshes) {
  Write("in/robot.xml", kRobot);
  Write("in/LICENSE", "licence");
  const std::string error = ErrorOf(Options());
  EXPECT_CONTAINS(error, "mesh file part.stl");
  EXPECT_CONTAINS(error, Path("in") + "/assets/part.stl");
  EXPECT_CONTAINS(error, "--meshes DIR");
  EXPECT_FALSE(fs::exists(Path("out")));
}

TEST_F(BadInputTest, MissingLicenceNamesLicence) {
  Write("in/robot.xml", kRobot);
  Write("meshes/part.stl", "");
  ImportOptions options = Options();
  options.meshes_dir = Path("meshes");
  EXPECT_CONTAINS(ErrorOf(options), "no LICENSE file in " + Path("in") +
                                        ": give the robot's licence file with --licence FILE");
  options.licence = Path("missing_licence");
  EXPECT_CONTAINS(ErrorOf(options), "--licence " + Path("missing_licence") + ": no such file");
}

TEST_F(BadInputTest, SeveralCandidateRobotsNeedModel) {
  Write("in/a.xml", kRobot);
  Write("in/b.xml", kRobot);
  ImportOptions options = Options();
  EXPECT_CONTAINS(ErrorOf(options), "several robot files in " + Path("in") +
                                        " (a.xml, b.xml): choose one with --model FILE");
  options.model = "c.xml";
  EXPECT_CONTAINS(ErrorOf(options), "--model c.xml: no such file in");
}

TEST_F(BadInputTest, AnIncludeThatIsMissingOrOutsideTheFolder) {
  Write("in/scene.xml", "<mujoco>\n  <include file=\"robot.xml\"/>\n</mujoco>\n");
  Write("in/LICENSE", "licence");
  ImportOptions options = Options();
  options.model = "scene.xml";
  EXPECT_CONTAINS(ErrorOf(options), "scene.xml includes robot.xml, which cannot be read");
  Write("in/scene.xml", "<mujoco>\n  <include file=\"../robot.xml\"/>\n</mujoco>\n");
  EXPECT_CONTAINS(ErrorOf(options), "scene.xml line 2: <include file=\"../robot.xml\"> is outside");
}

}  // namespace
}  // namespace kinema::robot_import
