// Which MJCF files of a model folder are the robot and its scenes:
// - `--model FILE` names the robot (a file inside the folder);
// - otherwise the scenes are the .xml files with "scene" in their name, and the robot is the one
//   file they include that has bodies; with no scene, the single other .xml;
// - several candidates: an error asking for --model.
// The scenes converted are those whose includes reach the robot.
#pragma once

#include <string>
#include <vector>

namespace kinema::robot_import {

struct ModelSelection {
  std::string robot;                // file name relative to the folder
  std::vector<std::string> scenes;  // scenes that include the robot
  std::vector<std::string> others;  // .xml files of the folder not converted
};

// Throws ImportError for a folder without .xml files, XML that does not parse (with its line), an
// unknown --model and an ambiguous choice.
ModelSelection SelectModelFiles(const std::string& source_dir, const std::string& model);

}  // namespace kinema::robot_import
