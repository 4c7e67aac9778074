// Dependency self-checks for the retarget library: Eigen (the IK solver's linear algebra) and
// MuJoCo kinematics (the robot model the IK runs on).
#pragma once

#include <vector>

#include "msgs/runtime/dependency_check.h"

namespace kinema::retarget {

// Eigen: a damped least-squares system (J Jᵀ + λ²I) x = e, as one IK iteration solves it,
// checked by its residual. MuJoCo: forward kinematics of a two-link planar arm compiled from a
// string, checked against the closed-form end position.
std::vector<msgs::DependencyCheck> CheckDependencies();

}  // namespace kinema::retarget
