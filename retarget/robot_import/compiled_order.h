// The instance elements of a model in the order MuJoCo numbers what it compiles from them, so
// that element i is compiled object i: actuators and tendons in document order, joints body by
// body (bodies depth first, each body's joints in its order).
#pragma once

#include <vector>

#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {

// `elements`: one model, MjcfFileSet::Elements.
std::vector<const ElementRef*> ActuatorElements(const std::vector<ElementRef>& elements);
std::vector<const ElementRef*> JointElements(const std::vector<ElementRef>& elements);
std::vector<const ElementRef*> TendonElements(const std::vector<ElementRef>& elements);

}  // namespace kinema::robot_import
