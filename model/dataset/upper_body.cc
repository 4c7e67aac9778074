#include "model/dataset/upper_body.h"

#include <cmath>

#include "model/motion/rotation.h"

namespace kinema::model::synthesis {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

Quaterniond Q(const Matrix3d& m) { return QuaternionFromMatrix(m); }

// The elbow's flexion axis, in the elbow's (rest) frame.
Vector3d ElbowAxis(int side) { return Vector3d(0.0, side == kLeftSide ? -1.0 : 1.0, 0.0); }

// A vector perpendicular to the unit `e1`: from the forward (z) axis, or the x axis when e1 points
// along z.
Vector3d ArmPerpendicular(const Vector3d& e1) {
  const Vector3d forward = PerpendicularPart(Vector3d::UnitZ(), e1);
  if (forward.norm() < 1e-9) return PerpendicularPart(Vector3d::UnitX(), e1);
  return forward;
}

}  // namespace

void SetTrunk(const TrunkPose& trunk, JointQuaternions* upper) {
  constexpr int kSpine[] = {3, 6, 9};
  constexpr double kShare[] = {0.4, 0.35, 0.25};
  for (int k = 0; k < 3; ++k) {
    const double w = kShare[k];
    (*upper)[kSpine[k]] =
        Q(RotationY(trunk.twist * w) * RotationX(trunk.flex * w) * RotationZ(-trunk.bend * w));
  }
}

void SetHead(const HeadPose& head, JointQuaternions* upper) {
  const Matrix3d neck =
      RotationY(head.yaw * 0.4) * RotationX(head.pitch * 0.4) * RotationZ(-head.roll * 0.4);
  const Matrix3d skull =
      RotationY(head.yaw * 0.6) * RotationX(head.pitch * 0.6) * RotationZ(-head.roll * 0.6);
  (*upper)[12] = Q(neck);
  (*upper)[15] = Q(skull);
}

void SetArm(const BodyGeometry& geometry, int side, const ArmPose& arm, JointQuaternions* upper) {
  const Vector3d axis = ElbowAxis(side);
  const Vector3d rest_dir = geometry.upper_arm[side];
  // The forearm bends toward axis x upper-arm direction; hinge = upper x bend.
  const Vector3d hinge = arm.upper_dir.cross(arm.bend_dir);
  const Matrix3d local = FrameOf(rest_dir, axis, ArmPerpendicular);
  const Matrix3d world = FrameOf(arm.upper_dir, hinge, ArmPerpendicular);
  (*upper)[16 + side] = Q(world * local.transpose());
  (*upper)[18 + side] = Q(Eigen::AngleAxisd(arm.elbow, axis).toRotationMatrix());
  (*upper)[20 + side] = Q(Eigen::AngleAxisd(arm.wrist, axis).toRotationMatrix());
}

ArmPose SwingArm(int side, double flexion, double abduction, double elbow) {
  const double s = SideSign(side);
  ArmPose arm;
  const Matrix3d r = RotationX(-flexion) * RotationZ(s * abduction);
  arm.upper_dir = r * (-Vector3d::UnitY());
  arm.bend_dir = r * Vector3d::UnitZ();
  arm.elbow = elbow;
  return arm;
}

ArmPose RestArm(const BodyStyle& style, int side) {
  return SwingArm(side, 0.05, style.arm_abduction, style.elbow_rest);
}

bool ReachArm(const BodyGeometry& geometry, int side, const Vector3d& wrist, const Vector3d& pole,
              JointQuaternions* upper) {
  const ThoraxFrame thorax = ComputeThorax(geometry, *upper);
  const Vector3d to_target = wrist - thorax.shoulder[side];
  Vector3d hinge = pole.cross(to_target.normalized());
  if (hinge.norm() < 1e-6) hinge = Vector3d::UnitX();
  const TwoBoneSolution solution =
      SolveTwoBone(geometry.upper_arm[side], geometry.forearm[side], ElbowAxis(side), 0.0, 2.6,
                   thorax.collar[side], thorax.shoulder[side], wrist, hinge.normalized());
  (*upper)[16 + side] = Q(solution.upper_local);
  (*upper)[18 + side] = Q(solution.lower_local);
  (*upper)[20 + side] = Quaterniond::Identity();
  return solution.reached;
}

Vector3d WristPosition(const BodyGeometry& geometry, int side, const JointQuaternions& upper) {
  const ThoraxFrame thorax = ComputeThorax(geometry, upper);
  const Matrix3d shoulder = thorax.collar[side] * upper[16 + side].toRotationMatrix();
  const Matrix3d elbow = shoulder * upper[18 + side].toRotationMatrix();
  return thorax.shoulder[side] + shoulder * geometry.upper_arm[side] +
         elbow * geometry.forearm[side];
}

void SetRestUpperBody(const BodyGeometry& geometry, const BodyStyle& style,
                      JointQuaternions* upper) {
  TrunkPose trunk;
  trunk.flex = style.trunk_lean;
  SetTrunk(trunk, upper);
  HeadPose head;
  head.pitch = style.head_pitch - 0.7 * style.trunk_lean;
  SetHead(head, upper);
  (*upper)[13] = Quaterniond::Identity();
  (*upper)[14] = Quaterniond::Identity();
  for (int side = 0; side < 2; ++side) SetArm(geometry, side, RestArm(style, side), upper);
}

void BlendUpper(const JointQuaternions& a, const JointQuaternions& b, double w,
                JointQuaternions* out) {
  for (int j = 0; j < kJointCount; ++j) (*out)[j] = Slerp(a[j], b[j], w);
}

void BlendArm(int side, const JointQuaternions& b, double w, JointQuaternions* a) {
  for (int j : {13 + side, 16 + side, 18 + side, 20 + side}) (*a)[j] = Slerp((*a)[j], b[j], w);
}

}  // namespace kinema::model::synthesis
