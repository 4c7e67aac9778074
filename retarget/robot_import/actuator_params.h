// The parameters of an MJCF actuator as MuJoCo 3 compiles them from its shortcut element
// (<position kp kv dampratio inheritrange>, <motor>, ...), so that the import can write them as
// the <general> element MuJoCo 2.2.2 reads the same way.
#pragma once

#include <tinyxml2.h>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "retarget/robot_import/default_classes.h"
#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {

inline constexpr int kPrmSize = 10;  // mjNGAIN = mjNBIAS = mjNDYN in both versions

struct ActuatorParams {
  std::string kind = "general";  // the last element applied
  std::string gaintype = "fixed";
  std::string biastype = "none";
  std::string dyntype = "none";
  std::array<double, kPrmSize> gainprm = {1};
  std::array<double, kPrmSize> biasprm = {};
  std::array<double, kPrmSize> dynprm = {1};
  double inheritrange = 0;  // > 0: the control range is the target's range scaled by it
  bool actlimited = false;  // set by <intvelocity>
  // Attributes MuJoCo 2.2.2's element of the same name lacks, met on the way (kv, dampratio,
  // inheritrange and timeconst of <position>, kv, dampratio and inheritrange of <intvelocity>).
  std::vector<std::string> new_attributes;
  // A <cylinder>, <muscle> or <adhesion> was applied: both versions compile it the same way,
  // and the import leaves it alone.
  bool native = false;

  // MuJoCo 3's rule for position-like actuators: biasprm[2] > 0 is a damping ratio, turned into
  // kv when the model is compiled (engine_setconst.c, set0).
  bool HasDampratio() const { return gainprm[0] == -biasprm[1] && biasprm[2] > 0; }
};

// What MuJoCo 3 compiles one actuator to: the reference the final model is checked against.
struct ActuatorExpectation {
  ActuatorParams params;  // biasprm[2] = -kv once pass 2 has run
  std::optional<std::vector<double>> ctrlrange, actrange, forcerange;  // set by the import
  bool kv_pending = false;  // a damping ratio pass 2 turns into kv
};

// Applies one actuator element, of a <default> or an instance, as MuJoCo 3's XML reader does:
// each shortcut sets its own parameters and keeps the others of `params` (the class default).
// Throws ImportError for a value that is no number, naming the element.
void ApplyActuatorElement(const ElementRef& element, ActuatorParams* params);

// The actuator default of class `cls`: MuJoCo's built-in actuator, then the actuator settings of
// every class from "main" down to `cls`, in order.
ActuatorParams ClassActuatorParams(const DefaultClasses& classes,
                                   const std::vector<ElementRef>& elements, const std::string& cls,
                                   const ElementRef& user);

// The leading entries of a parameter array worth writing: up to the last non-zero one, and at
// least `minimum`.
std::vector<double> SignificantPrefix(const std::array<double, kPrmSize>& prm, size_t minimum);

}  // namespace kinema::robot_import
