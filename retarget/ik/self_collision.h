// Self-collision inside the solve: the robot's collision-geom pairs whose bodies must not touch
// (retarget/self_collision_pairs.h) and, at a pose, those closer than the activation distance
// (MuJoCo's narrow phase on each pair, after a bounding-sphere test), for the solve's rows.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <vector>

#include "retarget/self_collision_pairs.h"

namespace kinema::retarget {

// A geom's bounding box in its own frame, m.
struct GeomBox {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
};

// Two collision geoms (geom1's type <= geom2's, as MuJoCo's collision table wants) and their
// narrow-phase function.
struct SelfCollisionGeomPair {
  int geom1 = -1, geom2 = -1;
  int body1 = -1, body2 = -1;
  mjfCollision collide = nullptr;
};

// A pair's nearest points when found: the signed distance then (m, < 0 penetrating), the
// witness point on each body's surface in that body's frame, and the normal from geom1 towards
// geom2 (world). Between detections the solve measures the pair as the separation of the two
// witness points along the normal, which is what the distance is to first order.
struct NearContact {
  double distance = 0.0;
  Eigen::Vector3d point1 = Eigen::Vector3d::Zero();  // on body1, body1's frame, m
  Eigen::Vector3d point2 = Eigen::Vector3d::Zero();  // on body2, body2's frame, m
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  int body1 = -1, body2 = -1;
};

class SelfCollisionGeoms {
 public:
  SelfCollisionGeoms() = default;
  // The pairs of collision geoms MuJoCo would collide (contype/conaffinity, <exclude>) on bodies
  // `bodies` counts.
  SelfCollisionGeoms(const mjModel& m, const SelfCollisionPairs& bodies);

  const std::vector<SelfCollisionGeomPair>& pairs() const { return pairs_; }

  // The contacts closer than `activation` at `d`'s pose (body and geom poses current), at
  // most `near->size()` of them, the closest; `scratch` holds mjMAXCONPAIR contacts. Returns how
  // many of `near` it filled. Allocates nothing.
  int FindNear(const mjModel& m, const mjData& d, double activation, mjContact* scratch,
               std::vector<NearContact>* near) const;

 private:
  std::vector<SelfCollisionGeomPair> pairs_;
  std::vector<GeomBox> boxes_;  // [ngeom]
};

}  // namespace kinema::retarget
