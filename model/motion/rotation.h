// Rotation conversions used by the 272-dim motion codec (see ../shared/REPRESENTATION.md).
//
// Conventions, everywhere in kinema::model:
//   - Rotation matrices act on column vectors: v_parent = R * v_child. A joint's "local"
//     rotation maps its own frame to its parent's; the root's maps the pelvis frame to the world.
//   - The world is Y up; the body faces +Z at rest. Angles are radians unless a name says deg.
//   - Quaternions are Eigen::Quaterniond, unit length, returned with w >= 0. Eigen's constructor
//     takes (w, x, y, z); its coeffs() storage order is (x, y, z, w). Wire order is (w, x, y, z).
//   - 6D: the first two ROWS of the matrix, row-major: six = {R(0,0), R(0,1), R(0,2),
//     R(1,0), R(1,1), R(1,2)}.
//
// Every function here is pure, allocation-free and safe to call from any thread. None throws.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kinema::model {

// Rows shorter than this (or a second row whose part orthogonal to the first is shorter than
// this) make a 6D rotation degenerate. Inputs are expected to have rows of about unit length.
inline constexpr double kDegenerate6dNorm = 1e-6;

// 6D -> rotation by Gram-Schmidt on the two rows: b1 = a1/|a1|, b2 = normalize(a2 - (b1.a2) b1),
// b3 = b1 x b2; the matrix has rows b1, b2, b3. `six` points to 6 doubles.
//
// Returns true when the input is regular. When it is degenerate (|a1| < kDegenerate6dNorm, or
// a2 zero or parallel to a1 within kDegenerate6dNorm) it still writes a proper rotation and
// returns false. The fallback: a degenerate a1 is replaced by (1, 0, 0); a degenerate a2 is
// replaced by the coordinate axis least aligned with b1. Rows with a NaN or infinite entry count
// as degenerate, so the result is always a finite proper rotation.
bool MatrixFrom6d(const double* six, Eigen::Matrix3d* rotation);

// Rotation -> 6D (the first two rows). `six` points to 6 writable doubles.
void MatrixTo6d(const Eigen::Matrix3d& rotation, double* six);

// The rotation by `angle` about +Y: [[c, 0, s], [0, 1, 0], [-s, 0, c]].
Eigen::Matrix3d RotationY(double angle);

// The rotations by `angle` about +X, [[1, 0, 0], [0, c, -s], [0, s, c]], and about +Z,
// [[c, -s, 0], [s, c, 0], [0, 0, 1]]. Both are Eigen::AngleAxisd(angle, axis).toRotationMatrix()
// bit for bit, so the entry on the axis is (1 - c) + c: 1 - 2^-53 rather than 1 for some angles
// with c < 0 (RotationY writes an exact 1). The procedural data set is built with these bits.
Eigen::Matrix3d RotationX(double angle);
Eigen::Matrix3d RotationZ(double angle);

// The spec's heading of a root rotation: -atan2(R(0,2), R(2,2)), in (-pi, pi]. RotationY of it
// removes the yaw: (RotationY(HeadingAngle(R)) * R)(0,2) == 0. When the body's Z axis points
// straight up or down both arguments are ~0 and the heading is 0 (atan2(0, 0)), never NaN.
double HeadingAngle(const Eigen::Matrix3d& root_rotation);

// Matrix -> unit quaternion with w >= 0 (Eigen's Shepperd-style conversion, renormalised).
Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& rotation);

// Axis-angle (axis * angle, rad) -> matrix / quaternion; exact at zero (identity).
Eigen::Matrix3d MatrixFromAxisAngle(const Eigen::Vector3d& axis_angle);
Eigen::Quaterniond QuaternionFromAxisAngle(const Eigen::Vector3d& axis_angle);

// Matrix -> axis-angle with angle in [0, pi]; zero for the identity.
Eigen::Vector3d AxisAngleFromMatrix(const Eigen::Matrix3d& rotation);

// Spherical linear interpolation along the shorter arc: t = 0 gives q0, t = 1 gives q1 (up to
// sign; the result has w >= 0). Falls back to normalised linear interpolation when the two are
// within 1e-9 rad, so it never divides by zero.
Eigen::Quaterniond Slerp(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double t);

// Geodesic angle between two rotations, rad, in [0, pi].
double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// Euler angles for R = Rz(z) * Ry(y) * Rx(x) (BVH "Zrotation Yrotation Xrotation"), returned
// as (z, y, x) in rad with y in [-pi/2, pi/2]. At gimbal lock (|y| = pi/2) x is set to 0.
Eigen::Vector3d EulerZyxFromMatrix(const Eigen::Matrix3d& rotation);
Eigen::Matrix3d MatrixFromEulerZyx(const Eigen::Vector3d& zyx);

}  // namespace kinema::model
