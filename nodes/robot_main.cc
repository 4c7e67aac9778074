// kinema_robot: robot models for Kinema (retarget/robot_import/robot_import.h).
//   kinema_robot import MJCF_DIR OUT_DIR [--model FILE] [--meshes DIR] [--licence FILE] [--force]
// Exit status: 0 success, 1 bad input or a model that does not load, 2 bad command line.
#include <cstdio>
#include <exception>
#include <functional>
#include <string>

#include "msgs/runtime/program.h"
#include "retarget/robot_import/robot_import.h"

int main(int argc, char** argv) {
  using namespace kinema;  // NOLINT: a main
  CLI::App app("Robot models for Kinema.");
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success, 1 bad input or a model that does not load, 2 bad command "
      "line.");

  robot_import::ImportOptions options;
  CLI::App* import = app.add_subcommand(
      "import", "convert a robot written for MuJoCo 3.x (MuJoCo Menagerie) for MuJoCo 2.2.2");
  import->footer(
      "Writes a model MuJoCo 2.2.2 loads with the same kinematics and, as far as 2.2.2 can "
      "express them, the same dynamics and actuators: OUT_DIR/<the source file names> (the robot "
      "and the scenes that include it), the meshes and textures the model references (meshdir "
      "layout kept), LICENSE, README and CHANGELOG, and OUT_DIR/import_report.md (every change "
      "with its source line, everything not carried over, the check that the result loads).\n"
      "The robot is the file the scene (a .xml with \"scene\" in its name) includes, else the "
      "only other .xml; give --model when there are several.\n"
      "Example: kinema_robot import mujoco_menagerie/unitree_g1 robots/unitree_g1\n"
      "Exit status: 0 success, 1 bad input or a model that does not load (one line "
      "\"kinema_robot import: ...\" on stderr), 2 bad command line.");
  import->add_option("MJCF_DIR", options.mjcf_dir, "folder with the robot's MJCF files")
      ->required();
  import->add_option("OUT_DIR", options.out_dir, "folder to write (new or empty, or --force)")
      ->required();
  import->add_option("--model", options.model, "the robot's MJCF file in MJCF_DIR");
  import->add_option("--meshes", options.meshes_dir,
                     "folder holding the meshes/textures when they are not at the model's "
                     "meshdir/texturedir relative to MJCF_DIR");
  import->add_option("--licence", options.licence,
                     "the robot's licence file, when MJCF_DIR has no LICENSE file");
  import->add_flag("--force", options.force, "write into OUT_DIR even if it holds files");

  if (const std::optional<int> status = msgs::ParseCommandLine(app, argc, argv)) return *status;
  // A command's error is one line "kinema_robot <command>: <what>" on stderr, exit status 1.
  const auto run = [](const char* command, const std::function<void()>& body) {
    try {
      body();
      return 0;
    } catch (const std::exception& e) {
      std::fflush(stdout);
      std::fprintf(stderr, "kinema_robot %s: %s\n", command, e.what());
      return msgs::kExitFailure;
    }
  };
  if (import->parsed()) {
    return run("import", [&] {
      std::printf("importing %s into %s\n", options.mjcf_dir.c_str(), options.out_dir.c_str());
      const robot_import::ImportSummary summary =
          robot_import::ImportRobot(options, [](const std::string& line) {
            std::printf("  %s\n", line.c_str());
            std::fflush(stdout);
          });
      std::printf("done:\n%s", robot_import::SummaryText(summary).c_str());
    });
  }
  return 0;
}
