// kinema_robot import: a robot model written for MuJoCo 3.x (MuJoCo Menagerie) converted into
// one MuJoCo 2.2.2 loads with the same kinematics and, as far as 2.2.2 can express them, the same
// dynamics and actuators.
//
//   ImportOptions options;
//   options.mjcf_dir = "mujoco_menagerie/unitree_g1";
//   options.out_dir = "robots/unitree_g1";
//   ImportSummary summary = ImportRobot(options, [](const std::string& line) { puts(...); });
//
// What it does, in order:
//  1. picks the robot and its scenes in mjcf_dir (model_selection.h) and parses them and every
//     file they include (tinyxml2);
//  2. converts what needs no compiled model (syntax_conversions.h, keyframes.h) and plans the
//     actuators (actuator_conversion.h);
//  3. copies the meshes, textures, height fields and skins the model references, keeping the
//     meshdir/texturedir layout, and the licence and provenance files (assets.h);
//  4. per model (the robot, then each scene): writes it without keyframes and loads it in
//     MuJoCo 2.2.2, dropping whatever the loader still rejects (fallback.h); from that compiled
//     model works out kv from dampratio, inherited ranges, actuator force ranges and checks the
//     keyframes' sizes;
//  5. writes the final files (source file names; unchanged files copied byte for byte), loads
//     each model again, compares every actuator with what MuJoCo 3 compiles, and writes
//     out_dir/import_report.md.
//
// Errors: ImportError (import_error.h) for bad input or a model that still does not load; when
// the import created out_dir, it removes it again. Not thread-safe: MuJoCo 2.2.2's XML loader is
// not re-entrant, so one import runs at a time in a process.
#pragma once

#include <functional>
#include <string>

#include "retarget/robot_import/import_error.h"
#include "retarget/robot_import/report.h"

namespace kinema::robot_import {

struct ImportOptions {
  std::string mjcf_dir;    // the folder with the robot's MJCF files
  std::string out_dir;     // where the converted model goes; must not exist or be empty
  std::string model;       // --model: the robot file in mjcf_dir; empty: found (model_selection.h)
  std::string meshes_dir;  // --meshes: where meshes/textures are when not at meshdir/texturedir
  std::string licence;     // --licence: the licence file when mjcf_dir has no LICENSE*
  bool force = false;      // --force: out_dir may exist and hold files (overwritten by name)
  int max_fixes = 100;     // attributes/elements dropped automatically before giving up
};

// One line of progress, e.g. "pass 1: g1.xml loads in MuJoCo 2.2.2 (29 actuators)".
using ProgressFn = std::function<void(const std::string& line)>;

// Runs the import. Returns what it did (also written to out_dir/import_report.md).
ImportSummary ImportRobot(const ImportOptions& options, const ProgressFn& progress = nullptr);

}  // namespace kinema::robot_import
