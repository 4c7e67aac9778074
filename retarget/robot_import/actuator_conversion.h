// Actuators and actuator force ranges, in two passes around a first load in MuJoCo 2.2.2.
//
// Pass 1 (PlanActuators): every actuator is read as MuJoCo 3 reads it, class defaults included
// (actuator_params.h). A <position> or <intvelocity> that uses kv, dampratio, inheritrange or
// timeconst (attributes 2.2.2's elements lack), and any actuator MuJoCo 3 would give a damping
// ratio or an inherited range, is rewritten as the <general> element with the same gains and
// biases (gaintype="fixed" biastype="affine" gainprm="kp" biasprm="0 -kp -kv"); such defaults are
// rewritten the same way. Joint and tendon actuatorfrcrange (also in defaults) is taken off.
//
// Pass 2 (CompleteActuators), on the model compiled from pass 1: kv = dampratio·2·sqrt(kp·m)
// with m = sum over dofs of M0_jj / moment_j^2 (M0: joint-space inertia at qpos0 incl. armature),
// MuJoCo 3's rule (engine_setconst.c, set0); inheritrange r -> ctrlrange (actrange for
// <intvelocity>) = the target's range scaled by r about its middle; each actuatorfrcrange -> the
// forcerange of the one actuator acting on that joint or tendon (divided by its gear, intersected
// with its own forcerange); several actuators or none: reported.
// Each actuator's ActuatorExpectation is what actuator_check.h compares the final model with.
#pragma once

#include <mujoco/mujoco.h>
#include <tinyxml2.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "retarget/robot_import/actuator_params.h"
#include "retarget/robot_import/change_log.h"
#include "retarget/robot_import/default_classes.h"
#include "retarget/robot_import/mjcf_files.h"
#include "retarget/robot_import/mujoco_loader.h"

namespace kinema::robot_import {

struct ActuatorRewrite {
  MjcfFile* file = nullptr;
  tinyxml2::XMLElement* element = nullptr;
  std::string before;       // the element as written in the source, all attributes
  std::string described;    // Describe() of it
  double dampratio = 0;     // > 0: kv is worked out in pass 2
  double inheritrange = 0;  // > 0: the range is worked out in pass 2
  std::vector<std::string> why;
};

struct ForceRange {
  MjcfFile* file = nullptr;
  tinyxml2::XMLElement* element = nullptr;  // the <joint>, <fixed> or <spatial> instance
  std::vector<double> range;                // [lo, hi], N or N·m
};

struct ActuatorPlan {
  std::vector<ActuatorRewrite> rewrites;
  std::vector<ForceRange> force_ranges;
  std::map<const tinyxml2::XMLElement*, ActuatorExpectation> expected;  // every actuator
};

// Pass 1 over the elements of files not converted yet. Throws ImportError for a bad value.
ActuatorPlan PlanActuators(const std::vector<ElementRef>& elements, const DefaultClasses& classes,
                           ChangeLog* log);

// Pass 2. `elements` is the model as it is now (MjcfFileSet::Elements), `model` compiled from it.
void CompleteActuators(ActuatorPlan* plan, const std::vector<ElementRef>& elements,
                       const mjModel& model, ChangeLog* log);

}  // namespace kinema::robot_import
