// Dependency self-checks for the sim library: MuJoCo physics (the playback and validation
// engine) and libpng (the report's pictures).
#pragma once

#include <vector>

#include "msgs/runtime/dependency_check.h"

namespace kinema::sim {

// MuJoCo: a box dropped onto a plane from a string-compiled MJCF comes to rest on it within
// one simulated second. libpng: an image encoded in memory decodes back to the same pixels.
std::vector<msgs::DependencyCheck> CheckDependencies();

// The falling-box experiment on its own, for tests: the box centre's height (m) and speed
// (m/s) after `seconds` of simulation from a drop at 0.5 m. Throws std::runtime_error if the
// built-in model does not compile (which would be a MuJoCo installation problem).
struct DropResult {
  double height = 0.0;  // m, box centre above the plane (the box half-size is 0.05 m)
  double speed = 0.0;   // m/s, linear speed of the box
  int steps = 0;        // simulation steps taken
};
DropResult DropBox(double seconds);

}  // namespace kinema::sim
