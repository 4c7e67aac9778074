// kinema_robot: robot models for Kinema (retarget/robot_import/robot_import.h,
// retarget/mapping_draft/mapping_draft.h).
//   kinema_robot import MJCF_DIR OUT_DIR [--model FILE] [--meshes DIR] [--licence FILE] [--force]
//   kinema_robot suggest ROBOT.xml --out DIR [--scene SCENE.xml] [--force]
// Exit status: 0 success, 1 bad input or a model that does not load, 2 bad command line.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "msgs/runtime/program.h"
#include "retarget/mapping_draft/mapping_draft.h"
#include "retarget/robot_import/model_selection.h"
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

  std::string suggest_robot, suggest_out, suggest_scene;
  bool suggest_force = false;
  CLI::App* suggest = app.add_subcommand(
      "suggest", "draft retarget.yaml and sim.yaml for a humanoid from its structure");
  suggest->footer(
      "Drafts DIR/retarget.yaml and DIR/sim.yaml from the robot's kinematic tree, joint axes and "
      "collision geometry, not its names: legs, arms, spine and head; the joint that bends each "
      "knee and elbow; T-pose or arms-down rest pose; the soles; wrist and toe targets where "
      "there is no such body; the initial pose from the first keyframe; PD gains, fall height "
      "and camera for the sim. Both name the robot (and the scene) relative to DIR. What the "
      "drafter is unsure of is marked \"# UNSURE:\" in the files and printed: check those, then "
      "kinema_retarget --config DIR/retarget.yaml metrics CLIP and kinema_sim --config "
      "DIR/sim.yaml validate (retarget/README.md, \"Your own robot\").\n"
      "Example: kinema_robot suggest robots/t1/t1.xml --out robots/t1\n"
      "Exit status: 0 success, 1 not a humanoid the drafter can map or a file error (one line "
      "\"kinema_robot suggest: ...\" on stderr), 2 bad command line.");
  suggest->add_option("ROBOT", suggest_robot, "the robot's MJCF (MuJoCo 2.2.2 loads it)")
      ->required();
  suggest->add_option("-o,--out", suggest_out, "folder for retarget.yaml and sim.yaml")->required();
  suggest->add_option(
      "--scene", suggest_scene,
      "the MJCF that includes the robot and adds a floor (default: the one "
      ".xml beside ROBOT with \"scene\" in its name that includes it, if there is one)");
  suggest->add_flag("--force", suggest_force, "replace retarget.yaml and sim.yaml in DIR");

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
  if (suggest->parsed()) {
    return run("suggest", [&] {
      namespace fs = std::filesystem;
      if (suggest_scene.empty()) {
        // The one scene beside the robot that includes it, found as the import finds it.
        const fs::path robot(suggest_robot);
        const fs::path folder = robot.parent_path().empty() ? "." : robot.parent_path();
        try {
          const std::vector<std::string> scenes =
              robot_import::SelectModelFiles(folder.string(), robot.filename().string()).scenes;
          if (scenes.size() == 1) suggest_scene = (folder / scenes.front()).string();
        } catch (const robot_import::ImportError&) {
          // No readable scene beside it: the draft names none and says so.
        }
      }
      // The drafts name the files relative to where they are written when they are in that
      // folder or below it, else by absolute path.
      const fs::path out = fs::absolute(suggest_out).lexically_normal();
      const auto relative = [&](const std::string& file) {
        if (file.empty()) return file;
        const fs::path absolute = fs::absolute(file).lexically_normal();
        const fs::path inside = absolute.lexically_relative(out);
        return inside.empty() || *inside.begin() == ".." ? absolute.string() : inside.string();
      };
      mapping_draft::DraftOptions options;
      options.robot_mjcf = relative(suggest_robot);
      options.robot_scene = relative(suggest_scene);
      const mapping_draft::RobotConfigDraft draft =
          mapping_draft::DraftRobotConfigs(suggest_robot, options);
      for (const std::string& path :
           mapping_draft::WriteRobotConfigDraft(draft, suggest_out, suggest_force)) {
        std::printf("wrote %s\n", path.c_str());
      }
      if (suggest_scene.empty()) {
        std::printf("no scene: the sim needs a floor (give --scene, or robot.scene in sim.yaml)\n");
      }
      if (draft.unsure.empty()) {
        std::printf("nothing marked unsure\n");
      } else {
        std::printf("unsure (marked \"# UNSURE:\" in the files; check these first):\n%s",
                    mapping_draft::UnsureList(draft).c_str());
      }
      std::printf(
          "next: kinema_retarget --config %s/retarget.yaml metrics CLIP, then batch and "
          "kinema_sim --config %s/sim.yaml validate\n",
          suggest_out.c_str(), suggest_out.c_str());
    });
  }
  return 0;
}
