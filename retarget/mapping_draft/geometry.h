// Measuring a MuJoCo model's collision geometry in a posed mjData (after mj_kinematics): how far
// a geom or a body reaches in a direction, the points a foot stands on, the far end of a limb.
// World frame, metres. Meshes are measured from their vertices; planes and height fields are
// left out (they are not part of a robot's body).
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace kinema::mapping_draft {

// A MuJoCo row-major 3x3 (9 doubles) as an Eigen matrix.
Eigen::Matrix3d RowMajor(const double* m);

// A geom that collides with something (contype or conaffinity set).
bool IsCollisionGeom(const mjModel& m, int geom);

// The support function: max over the geom's surface of p · direction (direction a unit vector).
// -inf for planes and height fields.
double GeomExtent(const mjModel& m, const mjData& d, int geom, const Eigen::Vector3d& direction);

// The same over a body's collision geoms; -inf if it has none.
double BodyExtent(const mjModel& m, const mjData& d, int body, const Eigen::Vector3d& direction);

// The points of a body's collision geoms that it would stand on: each geom's lowest points
// (a sphere's bottom, a capsule's two end bottoms, a cylinder's rim bottoms, a box's corners, a
// mesh's vertices), keeping those within `tolerance` (m) of the lowest. Empty without geoms.
std::vector<Eigen::Vector3d> SolePoints(const mjModel& m, const mjData& d, int body,
                                        double tolerance);

// The centre of the far end, along `direction`, of the body's collision geom reaching furthest
// that way: a sphere's centre, a capsule's end cap, a box's far face pulled in by its half
// thickness. False if the body has no collision geom.
bool DistalPoint(const mjModel& m, const mjData& d, int body, const Eigen::Vector3d& direction,
                 Eigen::Vector3d* point);

}  // namespace kinema::mapping_draft
