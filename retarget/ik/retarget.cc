// Retarget(): the human frame to targets, foot contacts, and the Gauss–Newton solve.
#include "retarget/ik/retarget.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include "retarget/ik/rotation.h"

namespace kinema::retarget {
namespace {

using msgs::kSmplJointCount;
using msgs::kSmplParents;
using msgs::SmplJoint;
using JointVectors = std::array<Eigen::Vector3d, kSmplJointCount>;
using JointMatrices = std::array<Eigen::Matrix3d, kSmplJointCount>;

constexpr double kDefaultFps = 30.0;
constexpr double kQuaternionTolerance = 1e-2;
constexpr int kHeelJoint[2] = {SmplJoint::kLeftAnkle, SmplJoint::kRightAnkle};
constexpr int kToeJoint[2] = {SmplJoint::kLeftFoot, SmplJoint::kRightFoot};

enum class Limb { kLegs, kArms, kSpine };

// The limb whose scale the bone parent(j) -> j takes.
Limb LimbOf(int j) {
  switch (j) {
    case SmplJoint::kLeftHip:
    case SmplJoint::kRightHip:
    case SmplJoint::kLeftKnee:
    case SmplJoint::kRightKnee:
    case SmplJoint::kLeftAnkle:
    case SmplJoint::kRightAnkle:
    case SmplJoint::kLeftFoot:
    case SmplJoint::kRightFoot:
      return Limb::kLegs;
    case SmplJoint::kLeftElbow:
    case SmplJoint::kRightElbow:
    case SmplJoint::kLeftWrist:
    case SmplJoint::kRightWrist:
      return Limb::kArms;
    default:
      return Limb::kSpine;
  }
}

bool Finite(const float* v, int n, double bound) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i]) || std::abs(v[i]) > bound) return false;
  }
  return true;
}

bool UnitQuaternion(const float* q) {
  const double n = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2] +
                             double(q[3]) * q[3]);
  return std::abs(n - 1.0) <= kQuaternionTolerance;
}

// Why the frame cannot be used, or nullptr.
const char* Validate(const msgs::SmplFrame& f) {
  if (!Finite(f.root_translation.data(), 3, kMaxInputPosition) ||
      !Finite(f.joint_positions.data(), 3 * kSmplJointCount, kMaxInputPosition)) {
    return "a position is NaN, infinite or beyond 1e4 m";
  }
  if (!Finite(f.root_orientation.data(), 4, 2.0) ||
      !Finite(f.local_rotations.data(), 4 * kSmplJointCount, 2.0)) {
    return "a rotation is NaN or infinite";
  }
  if (!UnitQuaternion(f.root_orientation.data()))
    return "root_orientation is not a unit quaternion";
  for (int j = 0; j < kSmplJointCount; ++j) {
    if (!UnitQuaternion(f.local_rotations.data() + 4 * j)) {
      return "a joint rotation is not a unit quaternion";
    }
  }
  return nullptr;
}

Eigen::Matrix3d QuaternionMatrix(const float* q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

// The human's rest-pose (T-pose) joint positions from one posed frame: each bone expressed in
// its parent's frame (exact for a rigid skeleton), chained from the pelvis at the origin.
void HumanRestPose(const JointVectors& p, const JointMatrices& g, JointVectors* rest) {
  (*rest)[0].setZero();
  for (int j = 1; j < kSmplJointCount; ++j) {
    const int parent = kSmplParents[j];
    (*rest)[j] = (*rest)[parent] + g[parent].transpose() * (p[j] - p[parent]);
  }
}

double LimbScale(const RetargetData& data, int j) {
  const Limb limb = LimbOf(j);
  return limb == Limb::kLegs   ? data.scale_legs
         : limb == Limb::kArms ? data.scale_arms
                               : data.scale_spine;
}

// What a stream's first frame fixes: the scales, the bone corrections and the height offset.
// `rest` is the human's rest pose, SMPL axes.
void MeasureStream(const RetargetModel& model, const JointVectors& rest, RetargetData& data) {
  const MappingConfig& map = model.mapping();
  const ScaleConfig& sc = map.scale;
  const auto len = [&](int a, int b) { return (rest[a] - rest[b]).norm(); };
  const double legs = 0.5 * (len(SmplJoint::kLeftHip, SmplJoint::kLeftKnee) +
                             len(SmplJoint::kLeftKnee, SmplJoint::kLeftAnkle) +
                             len(SmplJoint::kRightHip, SmplJoint::kRightKnee) +
                             len(SmplJoint::kRightKnee, SmplJoint::kRightAnkle));
  const double arms = 0.5 * (len(SmplJoint::kLeftShoulder, SmplJoint::kLeftElbow) +
                             len(SmplJoint::kLeftElbow, SmplJoint::kLeftWrist) +
                             len(SmplJoint::kRightShoulder, SmplJoint::kRightElbow) +
                             len(SmplJoint::kRightElbow, SmplJoint::kRightWrist));
  const double spine = (rest[SmplJoint::kPelvis] -
                        0.5 * (rest[SmplJoint::kLeftShoulder] + rest[SmplJoint::kRightShoulder]))
                           .norm();
  const auto ratio = [](double robot, double human, double fallback) {
    return (robot > 1e-3 && human > 1e-3) ? robot / human : fallback;
  };
  data.scale_legs = sc.legs     ? *sc.legs
                    : sc.global ? *sc.global
                                : ratio(model.robot_leg_length(), legs, 1.0);
  data.scale_arms = sc.arms     ? *sc.arms
                    : sc.global ? *sc.global
                                : ratio(model.robot_arm_length(), arms, data.scale_legs);
  data.scale_spine = sc.spine    ? *sc.spine
                     : sc.global ? *sc.global
                                 : ratio(model.robot_spine_length(), spine, data.scale_legs);

  // The scaled human's rest pose in robot axes, and its difference to the robot's.
  const Eigen::Matrix3d c = ik::SmplToRobot();
  JointVectors scaled;
  scaled[0].setZero();
  for (int j = 1; j < kSmplJointCount; ++j) {
    const int parent = kSmplParents[j];
    scaled[j] = scaled[parent] + LimbScale(data, j) * (c * (rest[j] - rest[parent]));
  }
  const std::array<Eigen::Vector3d, kSmplJointCount>& robot = model.rest_points();
  for (int j = 0; j < kSmplJointCount; ++j) {
    data.bone_corrections[j].setZero();
    const int a = model.mapped_ancestor()[j];
    if (model.TargetOf(j) < 0 || a < 0) continue;
    data.bone_corrections[j] = (robot[j] - robot[a]) - (scaled[j] - scaled[a]);
  }

  if (map.height_offset) {
    data.height_offset = *map.height_offset;
  } else if (model.standing_pelvis_height() > 0.0) {
    // A standing human's pelvis (ankles human_ankle_height above the floor, legs straight) maps
    // to the pelvis of the robot's initial (standing) pose.
    const double human_pelvis = map.human_ankle_height + 0.5 * (2.0 * rest[SmplJoint::kPelvis].y() -
                                                                rest[SmplJoint::kLeftAnkle].y() -
                                                                rest[SmplJoint::kRightAnkle].y());
    data.height_offset = model.standing_pelvis_height() - data.scale_legs * human_pelvis;
  } else if (model.has_feet()) {
    const double robot_ankle = 0.5 * (model.feet()[0].ankle_height + model.feet()[1].ankle_height);
    data.height_offset = robot_ankle - data.scale_legs * map.human_ankle_height;
  } else {
    data.height_offset = 0.0;
  }
}

// The human of `frame` in robot axes (heading removed, recentred); on the first frame of a
// stream also the heading, the origin and the scales.
void ConvertHuman(const RetargetModel& model, RetargetData& data, const msgs::SmplFrame& frame,
                  bool first) {
  const Eigen::Matrix3d c = ik::SmplToRobot();
  JointVectors p;
  JointMatrices g;
  for (int j = 0; j < kSmplJointCount; ++j) {
    p[j] = Eigen::Vector3d(frame.joint_positions[3 * j], frame.joint_positions[3 * j + 1],
                           frame.joint_positions[3 * j + 2]);
    const Eigen::Matrix3d local = j == 0 ? QuaternionMatrix(frame.root_orientation.data())
                                         : QuaternionMatrix(frame.local_rotations.data() + 4 * j);
    g[j] = j == 0 ? local : g[kSmplParents[j]] * local;
  }
  if (first) {
    const Eigen::Vector3d forward = c * g[0].col(2);  // the pelvis's +Z (SMPL forward)
    const double yaw = std::atan2(forward.y(), forward.x());
    data.heading =
        model.mapping().align_heading ? ik::RotationZ(-yaw) : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d pelvis = data.heading * c * p[0];
    data.origin = model.mapping().recenter ? Eigen::Vector3d(pelvis.x(), pelvis.y(), 0.0)
                                           : Eigen::Vector3d::Zero();
    JointVectors rest;
    HumanRestPose(p, g, &rest);
    MeasureStream(model, rest, data);
  }
  const Eigen::Matrix3d to_robot = data.heading * c;
  for (int j = 0; j < kSmplJointCount; ++j) {
    data.human_positions[j] = to_robot * p[j] - data.origin;
    data.human_rotations[j] = to_robot * g[j] * c.transpose();
  }
}

// Scaled human skeleton and the targets of the mapped bodies.
void BuildTargets(const RetargetModel& model, RetargetData& data) {
  const ContactConfig& contact = model.mapping().contact;
  const JointVectors& h = data.human_positions;
  JointVectors& s = data.scaled_positions;
  s[0] = data.scale_legs * Eigen::Vector3d(h[0].x(), h[0].y(), h[0].z() - contact.human_floor);
  s[0].z() += data.height_offset + contact.ground_height;
  // Scaled bones, plus the rest-pose corrections turned with each bone's parent; a correction
  // carries over to the joint's descendants.
  const double beta = model.mapping().bone_correction;
  JointVectors& correction = data.chain_corrections;
  correction[0].setZero();
  for (int j = 1; j < kSmplJointCount; ++j) {
    const int parent = kSmplParents[j];
    correction[j] = correction[parent];
    if (beta > 0.0) {
      correction[j] += beta * (data.human_rotations[parent] * data.bone_corrections[j]);
    }
    s[j] = s[parent] + LimbScale(data, j) * (h[j] - h[parent]);
  }
  for (int j = 1; j < kSmplJointCount; ++j) s[j] += correction[j];
  for (size_t i = 0; i < model.targets().size(); ++i) {
    const TargetSpec& t = model.targets()[i];
    data.target_positions[i] = s[t.smpl_joint];
    data.target_rotations[i] = data.human_rotations[t.smpl_joint] * t.rest_rotation;
  }
}

// The target pose of a foot body, from the first target mapped onto it; false if none is.
bool FootTargetPose(const RetargetModel& model, const RetargetData& data, int body,
                    Eigen::Vector3d* origin, Eigen::Matrix3d* rotation) {
  for (size_t i = 0; i < model.targets().size(); ++i) {
    const TargetSpec& t = model.targets()[i];
    if (t.body_id != body) continue;
    *rotation = data.target_rotations[i];
    *origin = data.target_positions[i] - *rotation * t.point;
    return true;
  }
  return false;
}

// RetargetData::body_shift applied to the targets above the knees.
void ShiftBody(const RetargetModel& model, RetargetData& data) {
  for (size_t i = 0; i < model.targets().size(); ++i) {
    const int j = model.targets()[i].smpl_joint;
    const bool below_hips =
        LimbOf(j) == Limb::kLegs && j != SmplJoint::kLeftHip && j != SmplJoint::kRightHip;
    if (!below_hips) data.target_positions[i].head<2>() += data.body_shift;
  }
}

// Where a planted sole corner is held: on the ground, at the foot's anchor.
Eigen::Vector3d PlantedCorner(const FootSpec& spec, const FootState& foot, int k, double ground) {
  const Eigen::Vector3d r =
      ik::RotationZ(foot.anchor.z()) *
      Eigen::Vector3d(spec.corners_rest[k].x(), spec.corners_rest[k].y(), 0.0);
  return Eigen::Vector3d(foot.anchor.x() + r.x(), foot.anchor.y() + r.y(), ground);
}

bool CornerPinned(const FootState& foot, int k) {
  return foot.anchored && (k < 2 ? foot.heel_planted : foot.toe_planted);
}

// The anchor that puts the sole point `rest` (foot frame, rest pose) above `ground` (x, y) with
// heading `yaw`.
Eigen::Vector3d AnchorPlacing(const Eigen::Vector2d& ground, const Eigen::Vector3d& rest,
                              double yaw) {
  const Eigen::Vector3d offset = ik::RotationZ(yaw) * Eigen::Vector3d(rest.x(), rest.y(), 0.0);
  return Eigen::Vector3d(ground.x() - offset.x(), ground.y() - offset.y(), yaw);
}

// A planted foot turns with the human's once the human foot has turned more than
// contact.pivot_after from its planted heading (ContactConfig::pivot_after), about the middle of
// its planted corners, which stay on the ground.
void PivotPlantedFoot(const RetargetModel& model, RetargetData& data, int side) {
  FootState& foot = data.feet[side];
  const FootSpec& spec = model.feet()[side];
  Eigen::Vector3d origin;
  Eigen::Matrix3d rotation;
  if (!FootTargetPose(model, data, spec.body_id, &origin, &rotation)) return;
  const double human_yaw = ik::YawOf(rotation * spec.rest_rotation.transpose());
  const double lag = std::remainder(human_yaw - foot.anchor.z(), 2.0 * M_PI);
  const double limit = model.mapping().contact.pivot_after;
  if (std::abs(lag) <= limit) return;
  const double yaw = foot.anchor.z() + (lag > 0 ? lag - limit : lag + limit);
  Eigen::Vector2d pivot = Eigen::Vector2d::Zero();
  Eigen::Vector3d mid_rest = Eigen::Vector3d::Zero();
  int planted = 0;
  for (int k = 0; k < 4; ++k) {
    if (!CornerPinned(foot, k)) continue;
    pivot += PlantedCorner(spec, foot, k, 0.0).head<2>();
    mid_rest += spec.corners_rest[k];
    ++planted;
  }
  if (planted == 0) return;
  foot.anchor = AnchorPlacing(pivot / planted, mid_rest / planted, yaw);
}

// Across the two feet's mean heading (yaws `a`, `b`), towards the left foot's side.
Eigen::Vector2d LeftOfMeanHeading(double a, double b) {
  const double yaw = std::atan2(std::sin(a) + std::sin(b), std::cos(a) + std::cos(b));
  return Eigen::Vector2d(-std::sin(yaw), std::cos(yaw));
}

// The widest gap between the left and right soles' footprints over the separating axes of the
// two rectangles (`axes`: each sole's forward and sideways direction on the ground, each tried
// both ways): how far the right sole's corners lie beyond the left's along `axis` (negative:
// the footprints overlap), and the two corners that bound it.
struct SoleGap {
  double gap = -std::numeric_limits<double>::infinity();
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  int left_k = 0, right_k = 0;
};
using SoleCorners = std::array<Eigen::Vector3d, 4>;
SoleGap WidestSoleGap(const SoleCorners& left, const SoleCorners& right,
                      const std::array<Eigen::Vector3d, 4>& axes) {
  SoleGap widest;
  for (const Eigen::Vector3d& axis : axes) {
    if (axis.isZero()) continue;  // no direction on the ground
    for (const Eigen::Vector3d& direction : {axis, Eigen::Vector3d(-axis)}) {
      int left_k = 0, right_k = 0;
      for (int k = 1; k < 4; ++k) {
        if (direction.dot(left[k]) > direction.dot(left[left_k])) left_k = k;
        if (direction.dot(right[k]) < direction.dot(right[right_k])) right_k = k;
      }
      const double gap = direction.dot(right[right_k] - left[left_k]);
      if (gap > widest.gap) widest = {gap, direction, left_k, right_k};
    }
  }
  return widest;
}

// How a planted foot's ground pose changed this frame. Ordered: the foot that moved most takes
// the push that keeps the feet apart.
enum class FootMove { kHeld = 0, kPivoted = 1, kLanded = 2 };

// Two planted feet are kept apart where they land or pivot: the foot that moved most this frame
// (`moved`: landed, then pivoted) is pushed away from the other, the two sharing the push if
// both moved alike, until (1) their origins are contact.foot_separation apart across the feet's
// mean heading and (2) their soles' footprints contact.sole_clearance apart, the shortest way,
// found on the separating axes of the two rectangles (their edge normals). The separation row holds
// the feet apart only while one swings. A landing follows the human foot, which in a quick pivot
// can come down beside the other one or across it; two feet pivoting on their balls in a spin
// stay where they are while the body turns over them; a toe pivoting round next to the other
// foot meets it: each would cross or clash the robot's legs. A foot landing next to one that
// pivots takes the whole push: the pivoting foot bears the weight, and a share of the push would
// slide it across the ground under that weight.
void SeparatePlantedFeet(const RetargetModel& model, RetargetData& data, const FootMove moved[2]) {
  if (moved[0] == FootMove::kHeld && moved[1] == FootMove::kHeld) return;
  const ContactConfig& c = model.mapping().contact;
  const double left_share = moved[0] == moved[1] ? 0.5 : (moved[0] > moved[1] ? 1.0 : 0.0);
  FootState& left_foot = data.feet[0];
  FootState& right_foot = data.feet[1];
  // Moves the left foot by `push` times its share and the right by the rest, the other way.
  const auto apply = [&](const Eigen::Vector2d& push) {
    left_foot.anchor.head<2>() += left_share * push;
    right_foot.anchor.head<2>() -= (1.0 - left_share) * push;
  };
  if (c.foot_separation > 0.0) {
    const Eigen::Vector2d left = LeftOfMeanHeading(left_foot.anchor.z(), right_foot.anchor.z());
    const double apart = left.dot(left_foot.anchor.head<2>() - right_foot.anchor.head<2>());
    if (apart < c.foot_separation) apply((c.foot_separation - apart) * left);
  }
  std::array<SoleCorners, 2> corners;
  std::array<Eigen::Vector3d, 4> axes;
  for (int side = 0; side < 2; ++side) {
    for (int k = 0; k < 4; ++k) {
      corners[side][k] = PlantedCorner(model.feet()[side], data.feet[side], k, 0.0);
    }
    const double yaw = data.feet[side].anchor.z();
    axes[2 * side] = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0.0);
    axes[2 * side + 1] = Eigen::Vector3d(-std::sin(yaw), std::cos(yaw), 0.0);
  }
  const SoleGap widest = WidestSoleGap(corners[0], corners[1], axes);
  // The left foot moves against the axis (from the left sole to the right), the right along it.
  if (widest.gap < c.sole_clearance) {
    apply(-(c.sole_clearance - widest.gap) * widest.axis.head<2>());
  }
}

// Planted-foot detection with hysteresis, and the ground pose of each newly planted foot.
void UpdateContacts(const RetargetModel& model, RetargetData& data, double dt, bool first) {
  const ContactConfig& c = model.mapping().contact;
  FootMove moved[2] = {FootMove::kHeld, FootMove::kHeld};
  for (int side = 0; side < 2; ++side) {
    FootState& foot = data.feet[side];
    const auto speed = [&](int j) {  // horizontal: a landing foot's fall does not count
      return first ? 0.0
                   : (data.human_positions[j] - data.human_positions_prev[j]).head<2>().norm() / dt;
    };
    foot.heel_height = data.human_positions[kHeelJoint[side]].z() - c.human_floor;
    foot.toe_height = data.human_positions[kToeJoint[side]].z() - c.human_floor;
    foot.heel_speed = speed(kHeelJoint[side]);
    foot.toe_speed = speed(kToeJoint[side]);
    const auto planted = [&](bool was, double height, double v, double on, double off) {
      if (!c.enabled || !model.has_feet()) return false;
      if (was) return !(height > off || v > c.speed_off);
      return height < on && v < c.speed_on;
    };
    foot.heel_planted = planted(foot.heel_planted, foot.heel_height, foot.heel_speed,
                                c.heel_height_on, c.heel_height_off);
    foot.toe_planted = planted(foot.toe_planted, foot.toe_height, foot.toe_speed, c.toe_height_on,
                               c.toe_height_off);
    // Corners still touching the ground (after the last frame) while no part is planted.
    const bool any_held_before =
        std::any_of(foot.held.begin(), foot.held.end(), [](bool h) { return h; });
    for (int k = 0; k < 4; ++k) {
      foot.held[k] = !first && !(foot.heel_planted || foot.toe_planted) &&
                     foot.corners[k].z() - c.ground_height < c.contact_distance;
      foot.held_at[k] = foot.corners[k].head<2>();
    }
    if (!foot.heel_planted && !foot.toe_planted) {
      foot.anchored = false;
      const double rise =
          c.swing_ramp_s > 0 ? c.swing_clearance * dt / c.swing_ramp_s : c.swing_clearance;
      foot.swing_floor = first ? 0.0 : std::min(c.swing_clearance, foot.swing_floor + rise);
      continue;
    }
    foot.swing_floor = 0.0;
    if (foot.anchored) {
      const Eigen::Vector3d held = foot.anchor;
      if (!first) PivotPlantedFoot(model, data, side);
      if (foot.anchor != held) moved[side] = FootMove::kPivoted;
      continue;
    }
    // A new plant. The foot goes down where the human's lands (its target pose; the last
    // solution if no target is on the foot body), flat, keeping the planted part's corners where
    // they are and the foot's heading.
    const FootSpec& spec = model.feet()[side];
    Eigen::Vector3d origin;
    Eigen::Matrix3d rotation;
    if (!FootTargetPose(model, data, spec.body_id, &origin, &rotation)) {
      origin = Eigen::Vector3d(data.mj->xpos + 3 * spec.body_id);
      rotation = ik::FromMj(data.mj->xmat + 9 * spec.body_id);
    }
    const double yaw = ik::YawOf(rotation * spec.rest_rotation.transpose());
    const int first_corner = foot.heel_planted ? 0 : 2;
    Eigen::Vector3d mid_world = Eigen::Vector3d::Zero(), mid_rest = Eigen::Vector3d::Zero();
    for (int k = first_corner; k < first_corner + 2; ++k) {
      // A foot already touching the ground plants where it touches; one in the air where the
      // human's lands.
      mid_world +=
          0.5 * (any_held_before ? foot.corners[k]
                                 : Eigen::Vector3d(origin + rotation * spec.corners_body[k]));
      mid_rest += 0.5 * spec.corners_rest[k];
    }
    foot.anchor = AnchorPlacing(mid_world.head<2>(), mid_rest, yaw);
    foot.anchored = true;
    moved[side] = FootMove::kLanded;
  }
  if (data.feet[0].anchored && data.feet[1].anchored) SeparatePlantedFeet(model, data, moved);
  for (int side = 0; side < 2; ++side)
    data.feet[side].anchor_moved = moved[side] != FootMove::kHeld;
}

// Two planted feet whose collision geometry is closer than self_collision.clearance after the
// solve (a foot that landed or pivoted into the other: its footprint, the sole rectangle, does
// not hold all of its geometry): the feet that got a new ground pose this frame are moved apart
// along the horizontal part of the pair's normal (or between the feet where that is nearly
// vertical), by what is missing. Only feet placed this frame move: a held plant stays put.
// Returns whether an anchor moved (the repair iterations then take the feet there).
bool SeparateTouchingPlantedFeet(const RetargetModel& model, RetargetData& data) {
  if (!model.has_feet() || !data.feet[0].anchored || !data.feet[1].anchored) return false;
  const bool left_moved = data.feet[0].anchor_moved, right_moved = data.feet[1].anchor_moved;
  if (!left_moved && !right_moved) return false;
  const int left = model.feet()[0].body_id, right = model.feet()[1].body_id;
  const double clearance = model.mapping().self_collision.clearance;
  const mjData* d = data.mj.get();
  const NearContact* worst = nullptr;
  for (int i = 0; i < data.near_count; ++i) {
    const NearContact& near = data.near_contacts[i];
    const bool feet =
        (near.body1 == left && near.body2 == right) || (near.body1 == right && near.body2 == left);
    if (feet && near.distance < clearance && (!worst || near.distance < worst->distance)) {
      worst = &near;
    }
  }
  if (worst == nullptr) return false;
  // From the left foot towards the right one.
  Eigen::Vector2d away = worst->normal.head<2>() * (worst->body1 == left ? 1.0 : -1.0);
  if (away.norm() < 0.3) {
    away = (Eigen::Vector3d(d->xpos + 3 * right) - Eigen::Vector3d(d->xpos + 3 * left)).head<2>();
  }
  if (away.norm() < 1e-9) return false;
  away.normalize();
  const double push = clearance - worst->distance;
  const double left_share = left_moved == right_moved ? 0.5 : (left_moved ? 1.0 : 0.0);
  data.feet[0].anchor.head<2>() -= left_share * push * away;
  data.feet[1].anchor.head<2>() += (1.0 - left_share) * push * away;
  return true;
}

// The first frame's starting pose: the initial pose turned about the vertical and moved on the
// ground so that the first target's body faces and stands where its target is.
void AlignInitialPose(const RetargetModel& model, RetargetData& data) {
  const mjModel& m = model.mj();
  mjData* d = data.mj.get();
  Eigen::Map<Eigen::VectorXd>(d->qpos, data.nq) = model.initial_qpos();
  mj_kinematics(&m, d);
  const int pelvis = model.TargetOf(SmplJoint::kPelvis);
  const int a = pelvis >= 0 ? pelvis : 0;
  const TargetSpec& t = model.targets()[a];
  const Eigen::Matrix3d body_rotation = ik::FromMj(d->xmat + 9 * t.body_id);
  const Eigen::Vector3d body_point =
      Eigen::Vector3d(d->xpos + 3 * t.body_id) + body_rotation * t.point;
  const Eigen::Matrix3d turn =
      ik::RotationZ(ik::YawOf(data.target_rotations[a] * body_rotation.transpose()));
  const Eigen::Vector3d goal(data.target_positions[a].x(), data.target_positions[a].y(),
                             body_point.z());
  const int r = model.robot().root_qpos_address();
  Eigen::Map<Eigen::Vector3d> root(d->qpos + r);
  root = turn * (Eigen::Vector3d(root) - body_point) + goal;
  Eigen::Map<Eigen::Vector4d> quat(d->qpos + r + 3);  // w x y z
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(turn) * Eigen::Quaterniond(quat[0], quat[1], quat[2], quat[3]);
  quat = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()).normalized();
}

// A watched row's place in the residual: a row at `row` if its margin is below 0 (returns 1),
// else watched (returns 0).
int PlaceWatchedRow(double weight, WatchedRow& watched, RetargetData& data, int row) {
  watched.free = watched.margin >= 0.0;
  if (watched.free) return 0;
  data.jacobian.row(row) = weight * watched.jacobian;
  data.residual[row] = -weight * watched.margin;
  return 1;
}

// The feet's separation across their mean heading while a foot is in swing (two planted feet
// are kept apart by moving their anchors: SeparatePlantedFeet), against contact.foot_separation.
// Returns the rows added (0 or 1).
int FootSeparationRow(const RetargetModel& model, RetargetData& data, int row) {
  const mjModel& m = model.mj();
  const mjData* d = data.mj.get();
  const FootSpec& left_foot = model.feet()[0];
  const FootSpec& right_foot = model.feet()[1];
  const auto heading = [&](const FootSpec& foot) {
    return ik::YawOf(ik::FromMj(d->xmat + 9 * foot.body_id) * foot.rest_rotation.transpose());
  };
  const Eigen::Vector2d across = LeftOfMeanHeading(heading(left_foot), heading(right_foot));
  const Eigen::Vector3d left(across.x(), across.y(), 0.0);
  const Eigen::Vector3d left_origin(d->xpos + 3 * left_foot.body_id);
  const Eigen::Vector3d right_origin(d->xpos + 3 * right_foot.body_id);
  const ContactConfig& c = model.mapping().contact;
  WatchedRow& w = data.separation;
  w.margin = left.dot(left_origin - right_origin) - c.foot_separation;
  mj_jac(&m, d, data.point_jacobian.data(), nullptr, left_origin.data(), left_foot.body_id);
  w.jacobian.noalias() = left.transpose() * data.point_jacobian;
  mj_jac(&m, d, data.point_jacobian.data(), nullptr, right_origin.data(), right_foot.body_id);
  w.jacobian.noalias() -= left.transpose() * data.point_jacobian;
  return PlaceWatchedRow(c.ground_weight, w, data, row);
}

// The gap between the two soles' footprints on the ground while a foot is in swing, against
// contact.sole_clearance: the widest gap over the separating axes of the two rectangles (each
// sole's forward and sideways direction), between the corners that bound it. A foot swinging
// round next to a planted one in a pivot can bring its toe over the other sole while their
// origins stay foot_separation apart across the heading. `corners` and `rotations` are the
// soles' world corners and the feet's orientations at this iterate. Returns the rows added (0
// or 1).
int SoleGapRow(const RetargetModel& model, RetargetData& data,
               const std::array<SoleCorners, 2>& corners,
               const std::array<Eigen::Matrix3d, 2>& rotations, int row) {
  const mjModel& m = model.mj();
  const mjData* d = data.mj.get();
  std::array<Eigen::Vector3d, 4> axes;
  for (int side = 0; side < 2; ++side) {
    for (int column = 0; column < 2; ++column) {
      // The sole's forward (column 0) or sideways direction on the ground; none (zero, skipped)
      // if it points straight up or down.
      Eigen::Vector3d axis =
          rotations[side] * model.feet()[side].rest_rotation.transpose().col(column);
      axis.z() = 0.0;
      axes[2 * side + column] = axis.norm() < 1e-6 ? Eigen::Vector3d::Zero() : axis.normalized();
    }
  }
  const SoleGap widest = WidestSoleGap(corners[0], corners[1], axes);
  if (!std::isfinite(widest.gap)) return 0;  // both soles on edge: no axis on the ground
  const ContactConfig& c = model.mapping().contact;
  WatchedRow& w = data.sole_gap;
  w.margin = widest.gap - c.sole_clearance;
  const int left_body = model.feet()[0].body_id, right_body = model.feet()[1].body_id;
  mj_jac(&m, d, data.point_jacobian.data(), nullptr, corners[1][widest.right_k].data(), right_body);
  w.jacobian.noalias() = widest.axis.transpose() * data.point_jacobian;
  mj_jac(&m, d, data.point_jacobian.data(), nullptr, corners[0][widest.left_k].data(), left_body);
  w.jacobian.noalias() -= widest.axis.transpose() * data.point_jacobian;
  return PlaceWatchedRow(c.ground_weight, w, data, row);
}

// The self-collision rows: each pair of collision geoms that must not touch and was closer than
// self_collision.activation when last detected keeps at least self_collision.clearance between
// its witness points along its normal (a residual row while closer, watched otherwise). `detect`:
// find the pairs anew at this iterate. Returns the rows added.
int SelfCollisionRows(const RetargetModel& model, RetargetData& data, bool detect, int row) {
  const mjModel& m = model.mj();
  const mjData* d = data.mj.get();
  const SelfCollisionConfig& c = model.mapping().self_collision;
  if (detect) {
    data.near_count = model.self_collision().FindNear(
        m, *d, c.activation, data.contact_scratch.data(), &data.near_contacts);
  }
  // Two planted feet are kept apart by moving their anchors (SeparatePlantedFeet): a row between
  // them would fight the plants.
  const bool feet_planted = model.has_feet() && data.feet[0].anchored && data.feet[1].anchored;
  const auto both_feet = [&](const NearContact& near) {
    const int left = model.feet()[0].body_id, right = model.feet()[1].body_id;
    return (near.body1 == left && near.body2 == right) ||
           (near.body1 == right && near.body2 == left);
  };
  int rows = 0;
  for (int i = 0; i < data.near_count; ++i) {
    const NearContact& near = data.near_contacts[i];
    if (feet_planted && both_feet(near)) {
      data.self_rows[i].free = false;  // neither a row nor watched
      continue;
    }
    const Eigen::Vector3d p1 = Eigen::Vector3d(d->xpos + 3 * near.body1) +
                               ik::FromMj(d->xmat + 9 * near.body1) * near.point1;
    const Eigen::Vector3d p2 = Eigen::Vector3d(d->xpos + 3 * near.body2) +
                               ik::FromMj(d->xmat + 9 * near.body2) * near.point2;
    WatchedRow& w = data.self_rows[i];
    w.margin = near.normal.dot(p2 - p1) - c.clearance;
    mj_jac(&m, d, data.point_jacobian.data(), nullptr, p2.data(), near.body2);
    w.jacobian.noalias() = near.normal.transpose() * data.point_jacobian;
    mj_jac(&m, d, data.point_jacobian.data(), nullptr, p1.data(), near.body1);
    w.jacobian.noalias() -= near.normal.transpose() * data.point_jacobian;
    rows += PlaceWatchedRow(c.weight, w, data, row + rows);
  }
  return rows;
}

// One stacked residual: weighted errors of the targets and sole corners at the current pose,
// with their Jacobians. Returns the row count.
int BuildResidual(const RetargetModel& model, RetargetData& data, bool detect_self_collision) {
  const mjModel& m = model.mj();
  const mjData* d = data.mj.get();
  int rows = 0;
  for (size_t i = 0; i < model.targets().size(); ++i) {
    const TargetSpec& t = model.targets()[i];
    const Eigen::Matrix3d rotation = ik::FromMj(d->xmat + 9 * t.body_id);
    const Eigen::Vector3d point = Eigen::Vector3d(d->xpos + 3 * t.body_id) + rotation * t.point;
    if (t.position_weight > 0.0) {
      mj_jac(&m, d, data.jacobian.row(rows).data(), nullptr, point.data(), t.body_id);
      data.jacobian.middleRows(rows, 3) *= t.position_weight;
      data.residual.segment<3>(rows) = t.position_weight * (data.target_positions[i] - point);
      rows += 3;
    }
    if (t.orientation_weight > 0.0) {
      mj_jac(&m, d, nullptr, data.jacobian.row(rows).data(), point.data(), t.body_id);
      data.jacobian.middleRows(rows, 3) *= t.orientation_weight;
      data.residual.segment<3>(rows) =
          t.orientation_weight * ik::LogMap(data.target_rotations[i] * rotation.transpose());
      rows += 3;
    }
  }
  if (model.mapping().self_collision.enabled) {
    rows += SelfCollisionRows(model, data, detect_self_collision, rows);
  }
  if (!model.has_feet()) return rows;
  const ContactConfig& c = model.mapping().contact;
  std::array<SoleCorners, 2> corners;
  std::array<Eigen::Matrix3d, 2> rotations;
  for (int side = 0; side < 2; ++side) {
    const FootSpec& spec = model.feet()[side];
    const FootState& foot = data.feet[side];
    const Eigen::Matrix3d& rotation = rotations[side] = ik::FromMj(d->xmat + 9 * spec.body_id);
    const Eigen::Vector3d origin(d->xpos + 3 * spec.body_id);
    for (int k = 0; k < 4; ++k) {
      const int index = 4 * side + k;
      const Eigen::Vector3d& corner = corners[side][k] = origin + rotation * spec.corners_body[k];
      data.corner_free[index] = false;
      if (CornerPinned(foot, k)) {
        mj_jac(&m, d, data.jacobian.row(rows).data(), nullptr, corner.data(), spec.body_id);
        data.jacobian.middleRows(rows, 3) *= c.plant_weight;
        data.residual.segment<3>(rows) =
            c.plant_weight * (PlantedCorner(spec, foot, k, c.ground_height) - corner);
        rows += 3;
        continue;
      }
      mj_jac(&m, d, data.point_jacobian.data(), nullptr, corner.data(), spec.body_id);
      if (foot.held[k]) {  // touching: it may rise, not slide
        data.jacobian.middleRows(rows, 2) = c.plant_weight * data.point_jacobian.topRows(2);
        data.residual.segment<2>(rows) = c.plant_weight * (foot.held_at[k] - corner.head<2>());
        rows += 2;
      }
      // Height above the corner's floor: the ground, raised by the swing clearance in a swing.
      data.corner_height[index] = corner.z() - c.ground_height - foot.swing_floor;
      data.corner_jacobian.row(index) = data.point_jacobian.row(2);
      if (data.corner_height[index] < 0.0) {  // below its floor: a row for its height
        data.jacobian.row(rows) = c.ground_weight * data.point_jacobian.row(2);
        data.residual[rows] = -c.ground_weight * data.corner_height[index];
        rows += 1;
      } else {
        data.corner_free[index] = true;  // watched: a step must not take it below (Solve)
      }
    }
  }
  data.separation.free = data.sole_gap.free = false;
  if (data.feet[0].anchored && data.feet[1].anchored) return rows;  // SeparatePlantedFeet
  if (c.foot_separation > 0.0) rows += FootSeparationRow(model, data, rows);
  rows += SoleGapRow(model, data, corners, rotations, rows);
  return rows;
}

struct Temporal {
  bool velocity = false;      // penalise q - q_prev
  bool acceleration = false;  // penalise (q - q_prev) - (q_prev - q_prev2)
  double velocity_scale = 1.0;
  double dt = 0.0;  // s since the previous frame (with velocity)
};

// The step's bounds for one joint dof at position q: its limits, the trust region and, from the
// previous frames, the joint's speed and acceleration limits (solver.max_joint_speed,
// max_joint_acceleration), which give way to the joint limits if they cannot both hold.
std::pair<double, double> JointStepBounds(const RetargetModel& model, const RetargetData& data,
                                          const Temporal& temporal, int dof, double q) {
  const SolverConfig& s = model.mapping().solver;
  const double lower = model.dof_lower()[dof] - q, upper = model.dof_upper()[dof] - q;
  double lo = std::max(-s.max_step, lower), hi = std::min(s.max_step, upper);
  if (temporal.velocity) {
    const double q_prev = data.q_prev[model.dof_qpos()[dof]];
    double from = q_prev - s.max_joint_speed * temporal.dt;
    double to = q_prev + s.max_joint_speed * temporal.dt;
    if (temporal.acceleration) {
      const double coasting = q_prev + data.v_prev[dof];
      const double reach = s.max_joint_acceleration * temporal.dt * temporal.dt;
      from = std::max(from, coasting - reach);
      to = std::min(to, coasting + reach);
    }
    if (from - q <= upper && to - q >= lower && from <= to) {
      lo = std::max(lo, std::min(from - q, 0.0));
      hi = std::min(hi, std::max(to - q, 0.0));
    }
  }
  return {std::min(lo, hi), hi};
}

// Per dof: Levenberg–Marquardt damping, the temporal and posture terms on the diagonal of the
// normal equations, and the step's bounds (the trust region, and the joint limits from the
// current pose). data.velocity is q ⊖ q_prev when temporal.velocity.
void AddDofTerms(const RetargetModel& model, RetargetData& data, const Temporal& temporal) {
  const mjData* d = data.mj.get();
  const SolverConfig& s = model.mapping().solver;
  const std::vector<bool>& is_root = model.dof_is_root();
  const std::vector<int>& dof_qpos = model.dof_qpos();
  for (int i = 0; i < data.nv; ++i) {
    double h = s.damping, g = 0.0;
    if (temporal.velocity) {
      const double w =
          (is_root[i] ? s.root_velocity_weight : s.velocity_weight) * temporal.velocity_scale;
      h += w * w;
      g -= w * w * data.velocity[i];
    }
    if (temporal.acceleration) {
      const double w = is_root[i] ? s.root_acceleration_weight : s.acceleration_weight;
      h += w * w;
      g -= w * w * (data.velocity[i] - data.v_prev[i]);
    }
    double lo = -s.max_step, hi = s.max_step;
    if (!is_root[i]) {
      const double q = d->qpos[dof_qpos[i]];
      const double w = s.posture_weight;
      h += w * w;
      g -= w * w * (q - model.initial_qpos()[dof_qpos[i]]);
      std::tie(lo, hi) = JointStepBounds(model, data, temporal, i, q);
    }
    data.hessian(i, i) += h;
    data.gradient[i] += g;
    data.lower[i] = lo;
    data.upper[i] = hi;
  }
}

// The step's problem at the current pose (kinematics done): the Gauss–Newton normal equations
// of the stacked residual with the per-dof terms, and the step's bounds.
void BuildStepProblem(const RetargetModel& model, RetargetData& data, const Temporal& temporal,
                      bool detect_self_collision) {
  const int rows = BuildResidual(model, data, detect_self_collision);
  const auto j = data.jacobian.topRows(rows);
  data.hessian.noalias() = j.transpose() * j;
  data.gradient.noalias() = j.transpose() * data.residual.head(rows);
  if (temporal.velocity) {
    mj_differentiatePos(&model.mj(), data.velocity.data(), 1.0, data.q_prev.data(), data.mj->qpos);
  }
  AddDofTerms(model, data, temporal);
}

// Adds to the step's problem the ground row of every free sole corner, and the row of every
// watched row, that data.step would take below 0. Returns whether it added any.
bool AddRowsTheStepViolates(const RetargetModel& model, RetargetData& data) {
  bool added = false;
  const double w2 = model.mapping().contact.ground_weight * model.mapping().contact.ground_weight;
  for (int k = 0; k < 8 && model.has_feet(); ++k) {
    if (!data.corner_free[k]) continue;
    const double predicted = data.corner_height[k] + data.corner_jacobian.row(k).dot(data.step);
    if (!(predicted < 0.0)) continue;
    data.hessian.noalias() +=
        w2 * data.corner_jacobian.row(k).transpose() * data.corner_jacobian.row(k);
    data.gradient.noalias() -= w2 * data.corner_height[k] * data.corner_jacobian.row(k).transpose();
    data.corner_free[k] = false;
    added = true;
  }
  const auto add_if_violated = [&](WatchedRow& watched, double weight_squared) {
    if (!watched.free || watched.margin + watched.jacobian.dot(data.step) >= 0.0) return;
    data.hessian.noalias() += weight_squared * watched.jacobian.transpose() * watched.jacobian;
    data.gradient.noalias() -= weight_squared * watched.margin * watched.jacobian.transpose();
    watched.free = false;
    added = true;
  };
  if (model.has_feet()) {
    for (WatchedRow* watched : {&data.separation, &data.sole_gap}) add_if_violated(*watched, w2);
  }
  const double self_weight = model.mapping().self_collision.weight;
  for (int i = 0; i < data.near_count; ++i) {
    add_if_violated(data.self_rows[i], self_weight * self_weight);
  }
  return added;
}

// The step into data.step: the box QP, with the ground as an inequality of the step. A free
// sole corner (or a watched row) that the step would take below the ground gets its row, and
// the step is solved again (at most once per row).
void SolveStep(const RetargetModel& model, RetargetData& data) {
  data.step.setZero();
  for (int pass = 0; pass <= 8; ++pass) {
    data.qp.Solve(data.hessian, data.gradient, data.lower, data.upper, &data.step);
    if (!AddRowsTheStepViolates(model, data)) break;
  }
}

void ApplyStep(const RetargetModel& model, RetargetData& data) {
  mjData* d = data.mj.get();
  mj_integratePos(&model.mj(), d->qpos, data.step.data(), 1.0);
  for (const RobotJoint& joint : model.robot().joints()) {  // rounding only: q + dq is inside
    d->qpos[joint.qpos_address] = std::clamp(d->qpos[joint.qpos_address], joint.lower, joint.upper);
  }
}

// Gauss–Newton with box-constrained steps; returns the iterations taken.
// One Gauss–Newton iteration from the pose in data.mj->qpos.
void Iterate(const RetargetModel& model, RetargetData& data, const Temporal& temporal,
             bool detect_self_collision) {
  mj_kinematics(&model.mj(), data.mj.get());
  mj_comPos(&model.mj(), data.mj.get());
  BuildStepProblem(model, data, temporal, detect_self_collision);
  SolveStep(model, data);
  ApplyStep(model, data);
}

// Whether a pair that must not touch is closer than half the clearance at the current pose
// (kinematics done): the pairs are detected anew.
bool SelfCollisionLeft(const RetargetModel& model, RetargetData& data) {
  const SelfCollisionConfig& c = model.mapping().self_collision;
  data.near_count = model.self_collision().FindNear(
      model.mj(), *data.mj, c.activation, data.contact_scratch.data(), &data.near_contacts);
  for (int i = 0; i < data.near_count; ++i) {
    if (data.near_contacts[i].distance < 0.5 * c.clearance) return true;
  }
  return false;
}

// Gauss–Newton with box-constrained steps; returns the iterations taken. Self-collision pairs are
// detected every self_collision.refresh_iterations; a pair that came close during the iterations
// without being watched gets up to self_collision.repair_iterations more, detected afresh.
int Solve(const RetargetModel& model, RetargetData& data, int max_iterations,
          const Temporal& temporal) {
  const SelfCollisionConfig& self_collision = model.mapping().self_collision;
  const bool start_with_last_frames = data.near_from_last_frame && temporal.velocity;
  int iteration = 0;
  while (iteration < max_iterations) {
    const bool detect = iteration % self_collision.refresh_iterations == 0 &&
                        !(iteration == 0 && start_with_last_frames);
    Iterate(model, data, temporal, detect);
    ++iteration;
    if (data.step.lpNorm<Eigen::Infinity>() < model.mapping().solver.tolerance) break;
  }
  data.near_from_last_frame = false;
  if (!self_collision.enabled) return iteration;
  for (int repair = 0; repair < self_collision.repair_iterations; ++repair) {
    mj_kinematics(&model.mj(), data.mj.get());
    const bool left = SelfCollisionLeft(model, data);
    data.near_from_last_frame = !left;  // found at the final pose
    if (!left) break;
    SeparateTouchingPlantedFeet(model, data);
    Iterate(model, data, temporal, false);
    ++iteration;
  }
  return iteration;
}

bool FiniteState(const RetargetData& data) {
  for (int i = 0; i < data.nq; ++i) {
    if (!std::isfinite(data.mj->qpos[i])) return false;
  }
  return true;
}

// Diagnostics of the solution: reached points, orientation errors, sole corners, residual.
double Evaluate(const RetargetModel& model, RetargetData& data) {
  const mjModel& m = model.mj();
  mjData* d = data.mj.get();
  mj_kinematics(&m, d);
  double sum = 0.0;
  int count = 0;
  for (size_t i = 0; i < model.targets().size(); ++i) {
    const TargetSpec& t = model.targets()[i];
    const Eigen::Matrix3d rotation = ik::FromMj(d->xmat + 9 * t.body_id);
    data.reached_positions[i] = Eigen::Vector3d(d->xpos + 3 * t.body_id) + rotation * t.point;
    data.orientation_errors[i] = ik::LogMap(data.target_rotations[i] * rotation.transpose()).norm();
    if (t.position_weight > 0.0) {
      sum += (data.target_positions[i] - data.reached_positions[i]).squaredNorm();
      ++count;
    }
  }
  if (model.has_feet()) {
    for (int side = 0; side < 2; ++side) {
      const FootSpec& spec = model.feet()[side];
      const Eigen::Matrix3d rotation = ik::FromMj(d->xmat + 9 * spec.body_id);
      const Eigen::Vector3d origin(d->xpos + 3 * spec.body_id);
      for (int k = 0; k < 4; ++k) {
        data.feet[side].corners[k] = origin + rotation * spec.corners_body[k];
      }
    }
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

void WriteFrame(const RetargetModel& model, const RetargetData& data, const msgs::SmplFrame& frame,
                double dt, msgs::RobotFrame* out) {
  const RobotModel& robot = model.robot();
  const mjData* d = data.mj.get();
  out->stream = frame.stream;
  out->source_seq = frame.seq;
  out->frame = frame.frame;
  out->t_wall_ns = frame.t_wall_ns;
  out->source_t_mono_ns = frame.t_mono_ns;
  out->end_of_stream = frame.end_of_stream;
  out->end_reason = frame.end_reason;
  out->model_hash = robot.hash();
  const int r = robot.root_qpos_address();
  for (int k = 0; k < 3; ++k) out->root_position[k] = static_cast<float>(d->qpos[r + k]);
  Eigen::Vector4d quat(d->qpos[r + 3], d->qpos[r + 4], d->qpos[r + 5], d->qpos[r + 6]);
  quat.normalize();
  for (int k = 0; k < 4; ++k) out->root_orientation[k] = static_cast<float>(quat[k]);
  const size_t n = robot.joints().size();
  out->joint_positions.resize(n);
  out->joint_velocities.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const RobotJoint& joint = robot.joints()[i];
    out->joint_positions[i] = static_cast<float>(d->qpos[joint.qpos_address]);
    out->joint_velocities[i] =
        data.frames == 0 ? 0.0f : static_cast<float>(data.velocity[joint.dof_address] / dt);
  }
  out->residual = static_cast<float>(data.last.residual);
}

}  // namespace

RetargetData::RetargetData(const RetargetModel& model)
    : owner(&model.mj()),
      nq(model.mj().nq),
      nv(model.mj().nv),
      mj(MakeData(model.mj())),
      qp(model.mj().nv, BoxQpOptions{model.mapping().solver.qp_iterations}) {
  const size_t n = model.targets().size();
  q_prev = Eigen::VectorXd::Zero(nq);
  q_prev2 = Eigen::VectorXd::Zero(nq);
  v_prev = Eigen::VectorXd::Zero(nv);
  for (auto& v : human_positions) v.setZero();
  for (auto& v : human_positions_prev) v.setZero();
  for (auto& v : scaled_positions) v.setZero();
  for (auto& v : bone_corrections) v.setZero();
  for (auto& v : chain_corrections) v.setZero();
  for (auto& r : human_rotations) r.setIdentity();
  target_positions.assign(n, Eigen::Vector3d::Zero());
  target_rotations.assign(n, Eigen::Matrix3d::Identity());
  reached_positions.assign(n, Eigen::Vector3d::Zero());
  orientation_errors.assign(n, 0.0);
  jacobian.setZero(model.max_rows() + 3, nv);  // + 3: a ground row is built in a 3-row block
  residual.setZero(model.max_rows() + 3);
  hessian.setZero(nv, nv);
  gradient.setZero(nv);
  lower.setZero(nv);
  upper.setZero(nv);
  step.setZero(nv);
  velocity.setZero(nv);
  scratch.setZero(nv);
  qpos_scratch = model.initial_qpos();
  corner_height.setZero();
  corner_jacobian.setZero(8, nv);
  separation.jacobian.setZero(nv);
  sole_gap.jacobian.setZero(nv);
  const int self_rows_kept =
      model.mapping().self_collision.enabled ? model.mapping().self_collision.max_rows : 0;
  near_contacts.assign(self_rows_kept, NearContact{});
  self_rows.assign(self_rows_kept, WatchedRow{0.0, Eigen::RowVectorXd::Zero(nv), false});
  contact_scratch.assign(mjMAXCONPAIR, mjContact{});
  point_jacobian.setZero(3, nv);
  Eigen::Map<Eigen::VectorXd>(mj->qpos, nq) = model.initial_qpos();
  Reset();
}

void RetargetData::Reset() {
  frames = 0;
  last_frame = 0;
  heading.setIdentity();
  origin.setZero();
  scale_legs = scale_arms = scale_spine = 1.0;
  height_offset = 0.0;
  pelvis_target_prev.setZero();
  body_shift.setZero();
  for (FootState& f : feet) f = FootState{};
  last = RetargetResult{};
  near_from_last_frame = false;
}

int SolveIk(const RetargetModel& model, RetargetData& data, int iterations) {
  if (data.owner != &model.mj()) {
    throw std::invalid_argument("SolveIk: the RetargetData was allocated for another model");
  }
  const int taken = Solve(model, data, iterations, Temporal{});
  data.last.residual = Evaluate(model, data);
  data.last.iterations = taken;
  return taken;
}

RetargetResult Retarget(const RetargetModel& model, RetargetData& data,
                        const msgs::SmplFrame& frame, msgs::RobotFrame* out) {
  if (data.owner != &model.mj() || out == nullptr) {
    throw std::invalid_argument(out == nullptr ? "Retarget: out is null"
                                               : "Retarget: the RetargetData was allocated for "
                                                 "another RetargetModel");
  }
  RetargetResult result;
  if (const char* reason = Validate(frame)) {
    result.status = RetargetStatus::kInvalidInput;
    result.reason = reason;
    return result;
  }
  const bool first = data.frames == 0;
  const double fps = std::isfinite(frame.fps) && frame.fps > 0.0f ? frame.fps : kDefaultFps;
  const uint64_t gap = !first && frame.frame > data.last_frame ? frame.frame - data.last_frame : 1;
  const double dt = static_cast<double>(gap) / fps;

  ConvertHuman(model, data, frame, first);
  BuildTargets(model, data);
  if (!data.body_shift.isZero()) ShiftBody(model, data);
  const int pelvis = model.TargetOf(SmplJoint::kPelvis);
  Temporal temporal;
  int iterations;
  if (first) {
    AlignInitialPose(model, data);
    iterations = model.mapping().solver.first_frame_iterations;
  } else {
    Eigen::Map<Eigen::VectorXd>(data.mj->qpos, data.nq) = data.q_prev;
    if (pelvis >= 0) {  // warm start: the root follows its target's motion since the last frame
      const int r = model.robot().root_qpos_address();
      Eigen::Map<Eigen::Vector3d>(data.mj->qpos + r) +=
          data.target_positions[pelvis] - data.pelvis_target_prev;
    }
    temporal.velocity = true;
    temporal.velocity_scale = 1.0 / static_cast<double>(gap);
    temporal.dt = dt;
    temporal.acceleration = data.frames >= 2 && gap == 1;
    iterations = model.mapping().solver.iterations;
  }
  mj_kinematics(&model.mj(), data.mj.get());
  UpdateContacts(model, data, dt, first);
  result.iterations = Solve(model, data, iterations, temporal);
  if (!FiniteState(data)) {  // not expected; keep the last good pose rather than emit NaN
    Eigen::Map<Eigen::VectorXd>(data.mj->qpos, data.nq) =
        first ? model.initial_qpos() : data.q_prev;
    result.status = RetargetStatus::kRecovered;
    result.reason = "the solver diverged; the previous pose was kept";
  }
  result.residual = Evaluate(model, data);
  if (first) {
    data.velocity.setZero();
    data.q_prev = Eigen::Map<const Eigen::VectorXd>(data.mj->qpos, data.nq);
    data.q_prev2 = data.q_prev;
    data.v_prev.setZero();
  } else {
    mj_differentiatePos(&model.mj(), data.velocity.data(), 1.0, data.q_prev.data(), data.mj->qpos);
    data.q_prev2 = data.q_prev;
    data.q_prev = Eigen::Map<const Eigen::VectorXd>(data.mj->qpos, data.nq);
    data.v_prev = data.velocity / static_cast<double>(gap);
  }
  data.last = result;
  WriteFrame(model, data, frame, dt, out);
  data.human_positions_prev = data.human_positions;
  if (pelvis >= 0) data.pelvis_target_prev = data.target_positions[pelvis];
  data.last_frame = frame.frame;
  ++data.frames;
  return result;
}

}  // namespace kinema::retarget
