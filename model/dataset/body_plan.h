// The per-frame body plan the motion generators write, the body geometry they plan with, and the
// solver that turns a plan into SMPL poses (two-bone leg IK, forward kinematics).
//
// Frames: world Y up, floor y = 0, rotations act on column vectors (model/motion/rotation.h). A
// foot's "pose" is the position of its ankle joint and the ankle's global rotation; with the
// rotation RotationY(yaw) the foot is flat and its foot (toe) joint is |foot.y| below the ankle.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "model/dataset/clip.h"
#include "model/motion/smpl_body.h"

namespace kinema::model::synthesis {

inline constexpr int kLeftSide = 0;
inline constexpr int kRightSide = 1;
// +1 for the left side (+X), -1 for the right.
inline double SideSign(int side) { return side == kLeftSide ? 1.0 : -1.0; }

// Lengths and offsets of one skeleton, precomputed for planning. Immutable.
struct BodyGeometry {
  explicit BodyGeometry(const Skeleton& skeleton);

  Skeleton skeleton;
  std::array<Eigen::Vector3d, 2> hip;    // pelvis -> hip joint, pelvis frame, m
  std::array<Eigen::Vector3d, 2> thigh;  // hip -> knee, rest, m
  std::array<Eigen::Vector3d, 2> shin;   // knee -> ankle, rest, m
  std::array<Eigen::Vector3d, 2> foot;   // ankle -> foot (toe) joint, rest, m
  std::array<Eigen::Vector3d, 2> heel;   // ankle -> heel contact point (not a joint), rest, m
  std::array<double, 2> leg_reach;       // hip -> ankle distance at zero knee flexion, m
  double ankle_height = 0.0;     // ankle above the floor with a flat foot, m (mean of sides)
  double hip_height = 0.0;       // hip joints above the pelvis, m (negative: below)
  double standing_height = 0.0;  // pelvis height standing straight, feet under the hips, m
  double leg_length = 0.0;       // hip joint to floor standing straight, m
  double hip_width = 0.0;        // distance between the hip joints, m
  double shoulder_height = 0.0;  // shoulder joints above the floor standing, m
  std::array<Eigen::Vector3d, 2> upper_arm;  // shoulder -> elbow, rest, m
  std::array<Eigen::Vector3d, 2> forearm;    // elbow -> wrist, rest, m

  // hip -> ankle distance at knee flexion `flexion` (rad), leg `side`.
  double LegLength(int side, double flexion) const;
};

// The world pose of a foot: ankle joint position (m) and the ankle's global rotation.
struct FootPose {
  Eigen::Vector3d ankle = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  // The foot's heading about +Y, rad: the knee's flexion plane follows it (the forward axis of
  // `rotation` would flip for a foot pitched beyond 90 deg).
  double yaw = 0.0;
};

// A foot placed on the floor: its toe (SMPL foot joint) position with the foot flat, and its yaw.
struct FootPlacement {
  Eigen::Vector3d toe = Eigen::Vector3d::Zero();  // y = 0 on the floor
  double yaw = 0.0;                               // rad about +Y
};

// The pose of a planted foot rolled by `pitch` (rad): pitch > 0 raises the heel about the toe
// joint (which stays at placement.toe), pitch < 0 raises the toes about the heel point (which
// stays where the flat foot's heel is). `yaw` overrides the placement's yaw (pivoting on the
// ball of the foot keeps the toe joint fixed).
FootPose PlantedFoot(const BodyGeometry& geometry, int side, const FootPlacement& placement,
                     double yaw, double pitch);
// The placement a flat foot pose corresponds to (toe joint, yaw from the foot's forward axis).
FootPlacement PlacementOf(const BodyGeometry& geometry, int side, const FootPose& pose);
// Raises a foot in the air so that neither its toe joint nor its heel point is below the floor.
void KeepAboveFloor(const BodyGeometry& geometry, int side, FootPose* pose);
// The contact label of a planted foot rolled by `pitch`.
FootContact ContactForPitch(double pitch);

struct FootTarget {
  FootPose pose;
  FootContact contact = FootContact::kFlat;
  // For a foot in the air: how much its orientation follows the shank instead of pose.rotation
  // ([0, 1]); at 1 the ankle's local rotation is RotationX(ankle_flexion) (+ = toes pointed).
  double shank_weight = 0.0;
  double ankle_flexion = 0.0;  // rad
};

// One frame of the plan.
struct BodyFrame {
  BodyFrame();
  Eigen::Vector3d pelvis;           // world position of the pelvis joint, m
  Eigen::Matrix3d pelvis_rotation;  // world rotation of the pelvis (with the heading)
  std::array<FootTarget, 2> feet;   // [left, right]
  // Knee direction: yaw of each knee's flexion plane relative to its foot's yaw, rad.
  std::array<double, 2> knee_yaw = {0.0, 0.0};
  // Local rotations of the non-leg joints (spine, neck, head, collars, arms); the entries of
  // the hips, knees, ankles and feet are ignored (the IK writes them).
  JointQuaternions upper;
};
using BodyPlan = std::vector<BodyFrame>;

// The part of `v` perpendicular to the unit vector `unit`.
inline Eigen::Vector3d PerpendicularPart(const Eigen::Vector3d& v, const Eigen::Vector3d& unit) {
  return v - v.dot(unit) * unit;
}

// The orthonormal frame [e1 e2 e3] (columns) with e1 along `primary` and e2 the part of
// `secondary` perpendicular to it. When the two are parallel (that part shorter than 1e-9),
// `fallback(e1)` gives the perpendicular vector to normalise instead: each chain knows which
// axis it cannot point along.
template <typename Fallback>
Eigen::Matrix3d FrameOf(const Eigen::Vector3d& primary, const Eigen::Vector3d& secondary,
                        Fallback fallback) {
  const Eigen::Vector3d e1 = primary.normalized();
  Eigen::Vector3d e2 = PerpendicularPart(secondary, e1);
  if (e2.norm() < 1e-9) e2 = fallback(e1);
  e2.normalize();
  Eigen::Matrix3d frame;
  frame.col(0) = e1;
  frame.col(1) = e2;
  frame.col(2) = e1.cross(e2);
  return frame;
}

// Two-bone IK. A chain root A (world position `root`, parent global rotation `parent`) ->
// middle joint B (rest offset `bone1` from A, in A's frame) -> end C (rest offset `bone2` from B).
// B is a hinge about `axis` (B's frame, unit) with flexion angle in [min_flex, max_flex].
// Solves for A's local rotation and B's flexion so that C reaches `target`, with the hinge axis
// as close as possible to `hinge_world` (unit, world). Unreachable targets are approached as
// closely as the flexion range allows. Writes A's and B's local rotations.
struct TwoBoneSolution {
  Eigen::Matrix3d upper_local;  // A's local rotation
  Eigen::Matrix3d lower_local;  // B's local rotation (about `axis`)
  double flexion = 0.0;         // rad
  bool reached = true;          // false when the flexion range clamped the solution
};
TwoBoneSolution SolveTwoBone(const Eigen::Vector3d& bone1, const Eigen::Vector3d& bone2,
                             const Eigen::Vector3d& axis, double min_flex, double max_flex,
                             const Eigen::Matrix3d& parent, const Eigen::Vector3d& root,
                             const Eigen::Vector3d& target, const Eigen::Vector3d& hinge_world);

// Knee flexion range of the solver, rad.
inline constexpr double kMaxKneeFlexion = 2.6;  // 149 deg

// Solves one frame: root and upper-body rotations from the plan, legs by SolveTwoBone (the
// knee's hinge is the foot's lateral axis turned by knee_yaw), ankles to the foot rotations,
// positions by ForwardKinematics. Writes every field of `pose` (fk_positions = positions).
void SolveBody(const BodyGeometry& geometry, const BodyFrame& frame, SmplPose* pose);

// Lowers the pelvis wherever a planted foot, or a foot in the air within 6 cm of its flat height,
// is farther from its hip than `reach_fraction` of the leg's reach, by a smooth (dilated, twice
// box-filtered) amount that is at least what each frame needs. Returns the largest lowering
// applied, m.
double KeepFeetReachable(const BodyGeometry& geometry, BodyPlan* plan,
                         double reach_fraction = 0.995);

// Global rotation and position of the thorax (spine3) and of each shoulder joint relative to
// the pelvis frame, from the plan's spine and collar rotations.
struct ThoraxFrame {
  Eigen::Matrix3d rotation;                 // spine3 global rotation, pelvis frame
  Eigen::Vector3d position;                 // spine3 position, pelvis frame, m
  std::array<Eigen::Matrix3d, 2> collar;    // collar global rotations, pelvis frame
  std::array<Eigen::Vector3d, 2> shoulder;  // shoulder joint positions, pelvis frame, m
};
ThoraxFrame ComputeThorax(const BodyGeometry& geometry, const JointQuaternions& upper);

}  // namespace kinema::model::synthesis
