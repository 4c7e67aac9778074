// The final check of the actuators: each one as MuJoCo 2.2.2 compiled the converted model,
// compared with what MuJoCo 3 compiles from the source (ActuatorExpectation): gain, bias and
// dynamics types, the parameters they use, and the ranges the import wrote.
#pragma once

#include <mujoco/mujoco.h>
#include <tinyxml2.h>

#include <map>
#include <vector>

#include "retarget/robot_import/actuator_params.h"
#include "retarget/robot_import/change_log.h"
#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {

struct ActuatorCheck {
  int checked = 0;   // actuators with an expectation
  int matching = 0;  // of those, compiled as MuJoCo 3 would
};
// Compares each actuator of `model` (compiled from `elements`) with its expectation; every
// difference is recorded as not carried over.
ActuatorCheck CheckActuators(
    const std::map<const tinyxml2::XMLElement*, ActuatorExpectation>& expected,
    const std::vector<ElementRef>& elements, const mjModel& model, ChangeLog* log);

}  // namespace kinema::robot_import
