// What one import did, and the two texts made from it: OUT_DIR/import_report.md (source, every
// change, everything not carried over, the verification in MuJoCo 2.2.2) and the short summary
// kinema_robot prints.
#pragma once

#include <string>
#include <vector>

#include "retarget/robot_import/assets.h"
#include "retarget/robot_import/change_log.h"
#include "retarget/robot_import/mujoco_loader.h"

namespace kinema::robot_import {

struct FileOutcome {
  std::string name;  // e.g. "g1.xml"
  std::string role;  // "robot", "scene" or "included"
  int changes = 0;   // 0: copied unchanged ("no change needed")
};

// The final files loaded in MuJoCo 2.2.2.
struct Verification {
  std::string file;  // the model's main file (robot or scene)
  ModelFigures figures;
  std::string warning;        // the loader's warning, if any
  int actuators_checked = 0;  // actuators compared with what MuJoCo 3 compiles
  int actuators_matching = 0;
};

struct ImportSummary {
  std::string source_dir;  // absolute
  std::string out_dir;     // absolute
  std::string meshes_dir;  // --meshes, absolute, or empty
  std::string robot;
  std::vector<std::string> scenes;
  std::vector<std::string> not_converted;  // other .xml files of the source folder
  std::vector<FileOutcome> files;
  std::vector<AssetFile> assets;
  std::string licence;                  // the licence file copied
  std::vector<std::string> provenance;  // LICENSE, README, CHANGELOG copied
  std::vector<Change> changes;
  std::vector<Loss> losses;
  std::vector<Verification> verified;
  std::string report;  // path of import_report.md
};

std::string ReportMarkdown(const ImportSummary& summary);
// A few lines for the terminal: files, counts, what was not carried over, the verification.
std::string SummaryText(const ImportSummary& summary);

}  // namespace kinema::robot_import
