// The conversions that need no compiled model: attributes and elements of MuJoCo 3.x that 2.2.2
// lacks, each turned into its 2.2.2 equivalent where there is one (integrator="implicitfast" ->
// "implicit", assetdir -> meshdir + texturedir, a light's type -> directional, a camera's sensor
// -> fovy, ccd_* -> mpr_*, a mesh's inertia="shell" -> shellinertia on its geoms, ...) and
// dropped with the reason otherwise; autolimits="true" where the file relies on the 3.x default;
// number lists that end in whitespace (2.2.2 reads their last value twice) trimmed. Actuators
// and keyframes have their own passes (actuator_conversion.h, keyframes.h).
#pragma once

#include <string>
#include <vector>

#include "retarget/robot_import/change_log.h"
#include "retarget/robot_import/default_classes.h"
#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {

// Converts the elements of `elements` (one model, MjcfFileSet::Elements) that belong to files
// not converted yet. `root` is the model's main file (where autolimits goes when no <compiler>
// of the model sets it). Throws ImportError for an element that changes the body tree and has no
// 2.2.2 equivalent (<frame>, <replicate>, <attach>, <flexcomp>). Deletes elements: refresh
// `elements` afterwards.
void ConvertSyntax(MjcfFile& root, const std::vector<ElementRef>& elements,
                   const DefaultClasses& classes, ChangeLog* log);

}  // namespace kinema::robot_import
