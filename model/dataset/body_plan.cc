#include "model/dataset/body_plan.h"

#include <algorithm>
#include <cmath>

#include "model/motion/rotation.h"

namespace kinema::model::synthesis {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// A vector perpendicular to the unit `e1`: from the x axis, or the y axis when e1 is close to x.
Vector3d AnyPerpendicular(const Vector3d& e1) {
  return PerpendicularPart(std::abs(e1.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY(), e1);
}

// The upper-body joints whose local rotations come from BodyFrame::upper.
constexpr int kUpperJoints[] = {3, 6, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21};

// Smallest `box`-radius moving average (edges replicated).
std::vector<double> BoxFilter(const std::vector<double>& x, int radius) {
  const int n = static_cast<int>(x.size());
  std::vector<double> out(x.size());
  for (int i = 0; i < n; ++i) {
    double sum = 0.0;
    for (int k = i - radius; k <= i + radius; ++k)
      sum += x[static_cast<size_t>(std::clamp(k, 0, n - 1))];
    out[static_cast<size_t>(i)] = sum / (2 * radius + 1);
  }
  return out;
}

}  // namespace

BodyGeometry::BodyGeometry(const Skeleton& skeleton_in) : skeleton(skeleton_in) {
  const auto& o = skeleton.offsets;
  for (int s = 0; s < 2; ++s) {
    hip[s] = o[1 + s];
    thigh[s] = o[4 + s];
    shin[s] = o[7 + s];
    foot[s] = o[10 + s];
    heel[s] = Vector3d(0.0, foot[s].y(), -0.45 * foot[s].z());
    upper_arm[s] = o[18 + s];
    forearm[s] = o[20 + s];
  }
  for (int s = 0; s < 2; ++s) leg_reach[s] = LegLength(s, 0.0);
  ankle_height = -0.5 * (foot[0].y() + foot[1].y());
  hip_height = 0.5 * (hip[0].y() + hip[1].y());
  standing_height = std::min(-foot[0].y() - (hip[0] + thigh[0] + shin[0]).y(),
                             -foot[1].y() - (hip[1] + thigh[1] + shin[1]).y());
  leg_length = standing_height + hip_height;
  hip_width = (hip[0] - hip[1]).norm();
  shoulder_height = standing_height + (o[3] + o[6] + o[9] + o[13] + o[16]).y();
}

double BodyGeometry::LegLength(int side, double flexion) const {
  return (thigh[side] + RotationX(flexion) * shin[side]).norm();
}

FootPose PlantedFoot(const BodyGeometry& geometry, int side, const FootPlacement& placement,
                     double yaw, double pitch) {
  const Matrix3d flat = RotationY(yaw);
  FootPose pose;
  pose.yaw = yaw;
  pose.rotation = flat * RotationX(pitch);
  if (pitch >= 0.0) {
    pose.ankle = placement.toe - pose.rotation * geometry.foot[side];
  } else {
    const Vector3d heel = placement.toe - flat * geometry.foot[side] + flat * geometry.heel[side];
    pose.ankle = heel - pose.rotation * geometry.heel[side];
  }
  return pose;
}

FootPlacement PlacementOf(const BodyGeometry& geometry, int side, const FootPose& pose) {
  FootPlacement placement;
  placement.yaw = pose.yaw;
  placement.toe = pose.ankle + pose.rotation * geometry.foot[side];
  return placement;
}

void KeepAboveFloor(const BodyGeometry& geometry, int side, FootPose* pose) {
  const double toe = (pose->ankle + pose->rotation * geometry.foot[side]).y();
  const double heel = (pose->ankle + pose->rotation * geometry.heel[side]).y();
  const double low = std::min(toe, heel);
  if (low < 0.0) pose->ankle.y() -= low;
}

FootContact ContactForPitch(double pitch) {
  if (pitch > 1e-6) return FootContact::kToe;
  if (pitch < -1e-6) return FootContact::kHeel;
  return FootContact::kFlat;
}

BodyFrame::BodyFrame() : pelvis(Vector3d::Zero()), pelvis_rotation(Matrix3d::Identity()) {
  upper.fill(Eigen::Quaterniond::Identity());
}

TwoBoneSolution SolveTwoBone(const Vector3d& bone1, const Vector3d& bone2, const Vector3d& axis,
                             double min_flex, double max_flex, const Matrix3d& parent,
                             const Vector3d& root, const Vector3d& target,
                             const Vector3d& hinge_world) {
  Vector3d to_target = target - root;
  double d = to_target.norm();
  if (d < 1e-9) {
    to_target = -Vector3d::UnitY();
    d = 1e-9;
  }
  // |bone1 + R(a) bone2|^2 = |b1|^2 + |b2|^2 + 2 (a0 + b cos a + c sin a).
  const double a0 = bone1.dot(axis) * axis.dot(bone2);
  const double b = bone1.dot(bone2) - a0;
  const double c = bone1.dot(axis.cross(bone2));
  const double k = 0.5 * (d * d - bone1.squaredNorm() - bone2.squaredNorm()) - a0;
  const double r = std::hypot(b, c);
  const double ratio = k / r;
  TwoBoneSolution solution;
  double flexion = std::atan2(c, b) + std::acos(std::clamp(ratio, -1.0, 1.0));
  solution.reached = std::abs(ratio) <= 1.0 && flexion >= min_flex && flexion <= max_flex;
  flexion = std::clamp(flexion, min_flex, max_flex);
  solution.flexion = flexion;
  solution.lower_local = Eigen::AngleAxisd(flexion, axis).toRotationMatrix();
  const Vector3d reach = bone1 + solution.lower_local * bone2;
  const Matrix3d local_frame = FrameOf(reach, axis, AnyPerpendicular);
  const Matrix3d world_frame = FrameOf(to_target, hinge_world, AnyPerpendicular);
  solution.upper_local = parent.transpose() * world_frame * local_frame.transpose();
  return solution;
}

void SolveBody(const BodyGeometry& geometry, const BodyFrame& frame, SmplPose* pose) {
  const auto& offsets = geometry.skeleton.offsets;
  pose->local_rotations[0] = frame.pelvis_rotation;
  for (int j : kUpperJoints) pose->local_rotations[j] = frame.upper[j].toRotationMatrix();
  for (int side = 0; side < 2; ++side) {
    const int hip = 1 + side, knee = 4 + side, ankle = 7 + side, toe = 10 + side;
    const FootTarget& target = frame.feet[side];
    const Vector3d hip_position = frame.pelvis + frame.pelvis_rotation * offsets[hip];
    const double yaw = target.pose.yaw + frame.knee_yaw[side];
    const Vector3d hinge = RotationY(yaw) * Vector3d::UnitX();
    const TwoBoneSolution leg =
        SolveTwoBone(offsets[knee], offsets[ankle], Vector3d::UnitX(), 0.0, kMaxKneeFlexion,
                     frame.pelvis_rotation, hip_position, target.pose.ankle, hinge);
    pose->local_rotations[hip] = leg.upper_local;
    pose->local_rotations[knee] = leg.lower_local;
    const Matrix3d knee_global = frame.pelvis_rotation * leg.upper_local * leg.lower_local;
    pose->local_rotations[ankle] = knee_global.transpose() * target.pose.rotation;
    if (target.shank_weight > 0.0) {
      // Toward the shank-relative orientation, as far as the toes stay above the floor.
      const Vector3d ankle_position =
          hip_position + frame.pelvis_rotation * leg.upper_local *
                             (offsets[knee] + leg.lower_local * offsets[ankle]);
      const Eigen::Quaterniond world = QuaternionFromMatrix(pose->local_rotations[ankle]);
      const Eigen::Quaterniond shank = QuaternionFromMatrix(RotationX(target.ankle_flexion));
      for (double w = std::min(target.shank_weight, 1.0); w > 0.0; w -= 0.1) {
        const Matrix3d local = Slerp(world, shank, w).toRotationMatrix();
        if ((ankle_position + knee_global * local * offsets[toe]).y() >= 0.0) {
          pose->local_rotations[ankle] = local;
          break;
        }
      }
    }
    pose->local_rotations[toe].setIdentity();
  }
  pose->root_position = frame.pelvis;
  ForwardKinematics(geometry.skeleton, frame.pelvis, pose->local_rotations, &pose->positions);
  pose->fk_positions = pose->positions;
  SyncQuaternions(pose);
}

double KeepFeetReachable(const BodyGeometry& geometry, BodyPlan* plan, double reach_fraction) {
  const size_t n = plan->size();
  std::vector<double> need(n, 0.0);
  bool any = false;
  for (size_t i = 0; i < n; ++i) {
    const BodyFrame& frame = (*plan)[i];
    for (int side = 0; side < 2; ++side) {
      // Planted feet, and feet in the air close to the floor (about to land or just lifted):
      // a leg that cannot reach those would snap straight and pop.
      const Vector3d& ankle = frame.feet[side].pose.ankle;
      if (frame.feet[side].contact == FootContact::kNone &&
          ankle.y() > geometry.ankle_height + 0.06) {
        continue;
      }
      const Vector3d hip = frame.pelvis + frame.pelvis_rotation * geometry.hip[side];
      const double reach = reach_fraction * geometry.leg_reach[side];
      const Vector3d delta = hip - ankle;
      if (delta.norm() <= reach) continue;
      const double horizontal = std::hypot(delta.x(), delta.z());
      const double allowed = std::sqrt(std::max(reach * reach - horizontal * horizontal, 0.0));
      need[i] = std::max(need[i], delta.y() - allowed);
      any = true;
    }
  }
  if (!any) return 0.0;
  constexpr int kRadius = 4;  // frames; at 30 fps the lowering spreads over ~0.5 s
  std::vector<double> dilated(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const size_t lo = i >= 2 * kRadius ? i - 2 * kRadius : 0;
    const size_t hi = std::min(n - 1, i + 2 * kRadius);
    for (size_t k = lo; k <= hi; ++k) dilated[i] = std::max(dilated[i], need[k]);
  }
  const std::vector<double> lowering = BoxFilter(BoxFilter(dilated, kRadius), kRadius);
  double largest = 0.0;
  for (size_t i = 0; i < n; ++i) {
    (*plan)[i].pelvis.y() -= lowering[i];
    largest = std::max(largest, lowering[i]);
  }
  return largest;
}

ThoraxFrame ComputeThorax(const BodyGeometry& geometry, const JointQuaternions& upper) {
  const auto& o = geometry.skeleton.offsets;
  ThoraxFrame thorax;
  Matrix3d g = upper[3].toRotationMatrix();
  Vector3d p = o[3];
  p += g * o[6];
  g = g * upper[6].toRotationMatrix();
  p += g * o[9];
  g = g * upper[9].toRotationMatrix();
  thorax.rotation = g;
  thorax.position = p;
  for (int s = 0; s < 2; ++s) {
    const Vector3d collar_position = p + g * o[13 + s];
    thorax.collar[s] = g * upper[13 + s].toRotationMatrix();
    thorax.shoulder[s] = collar_position + thorax.collar[s] * o[16 + s];
  }
  return thorax;
}

}  // namespace kinema::model::synthesis
