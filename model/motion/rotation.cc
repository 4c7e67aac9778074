#include "model/motion/rotation.h"

#include <algorithm>
#include <cmath>

namespace kinema::model {
namespace {

bool Usable(double norm) { return std::isfinite(norm) && norm >= kDegenerate6dNorm; }

Eigen::Quaterniond PositiveW(Eigen::Quaterniond q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

}  // namespace

bool MatrixFrom6d(const double* six, Eigen::Matrix3d* rotation) {
  bool regular = true;
  Eigen::Vector3d a1(six[0], six[1], six[2]);
  const Eigen::Vector3d a2(six[3], six[4], six[5]);
  double n1 = a1.norm();
  if (!Usable(n1)) {
    a1 = Eigen::Vector3d::UnitX();
    n1 = 1.0;
    regular = false;
  }
  const Eigen::Vector3d b1 = a1 / n1;
  Eigen::Vector3d u = a2 - b1.dot(a2) * b1;
  double n2 = u.norm();
  if (!Usable(n2)) {
    // The axis least aligned with b1 has |b1_k| <= 1/sqrt(3), so its orthogonal part has a norm
    // of at least sqrt(2/3).
    Eigen::Index k = 0;
    b1.cwiseAbs().minCoeff(&k);
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    u = e - b1.dot(e) * b1;
    n2 = u.norm();
    regular = false;
  }
  const Eigen::Vector3d b2 = u / n2;
  rotation->row(0) = b1.transpose();
  rotation->row(1) = b2.transpose();
  rotation->row(2) = b1.cross(b2).transpose();
  return regular;
}

void MatrixTo6d(const Eigen::Matrix3d& rotation, double* six) {
  for (int c = 0; c < 3; ++c) {
    six[c] = rotation(0, c);
    six[3 + c] = rotation(1, c);
  }
}

Eigen::Matrix3d RotationY(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d r;
  r << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
  return r;
}

Eigen::Matrix3d RotationX(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

Eigen::Matrix3d RotationZ(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

double HeadingAngle(const Eigen::Matrix3d& root_rotation) {
  return -std::atan2(root_rotation(0, 2), root_rotation(2, 2));
}

Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  return PositiveW(q);
}

Eigen::Quaterniond QuaternionFromAxisAngle(const Eigen::Vector3d& axis_angle) {
  const double angle = axis_angle.norm();
  if (angle < 1e-12) {
    // sin(a/2)/a -> 1/2: first order, then renormalised.
    Eigen::Quaterniond q(1.0, 0.5 * axis_angle.x(), 0.5 * axis_angle.y(), 0.5 * axis_angle.z());
    q.normalize();
    return q;
  }
  const double s = std::sin(0.5 * angle) / angle;
  return PositiveW(Eigen::Quaterniond(std::cos(0.5 * angle), s * axis_angle.x(), s * axis_angle.y(),
                                      s * axis_angle.z()));
}

Eigen::Matrix3d MatrixFromAxisAngle(const Eigen::Vector3d& axis_angle) {
  return QuaternionFromAxisAngle(axis_angle).toRotationMatrix();
}

Eigen::Vector3d AxisAngleFromMatrix(const Eigen::Matrix3d& rotation) {
  const Eigen::Quaterniond q = QuaternionFromMatrix(rotation);
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return v * (2.0 * std::atan2(s, q.w()) / s);
}

Eigen::Quaterniond Slerp(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double t) {
  Eigen::Vector4d a = q0.coeffs(), b = q1.coeffs();
  if (a.dot(b) < 0.0) b = -b;
  // The angle between the two 4-vectors, accurate for small angles too (unlike acos of the dot
  // product): |a - b| = 2 sin(phi/2), |a + b| = 2 cos(phi/2).
  const double phi = 2.0 * std::atan2((a - b).norm(), (a + b).norm());
  const double s = std::sin(phi);
  Eigen::Vector4d mixed;
  if (s < 1e-9) {
    mixed = (1.0 - t) * a + t * b;
  } else {
    mixed = (std::sin((1.0 - t) * phi) / s) * a + (std::sin(t * phi) / s) * b;
  }
  Eigen::Quaterniond out;
  out.coeffs() = mixed.normalized();
  return PositiveW(out);
}

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Quaterniond q = QuaternionFromMatrix(a.transpose() * b);
  return 2.0 * std::atan2(q.vec().norm(), q.w());
}

Eigen::Vector3d EulerZyxFromMatrix(const Eigen::Matrix3d& r) {
  const double cy = std::hypot(r(0, 0), r(1, 0));
  const double y = std::atan2(-r(2, 0), cy);
  if (cy < 1e-12) {
    // Gimbal lock: only z - x (or z + x) is defined; put it all in z.
    return Eigen::Vector3d(std::atan2(-r(0, 1), r(1, 1)), y, 0.0);
  }
  return Eigen::Vector3d(std::atan2(r(1, 0), r(0, 0)), y, std::atan2(r(2, 1), r(2, 2)));
}

Eigen::Matrix3d MatrixFromEulerZyx(const Eigen::Vector3d& zyx) {
  return (Eigen::AngleAxisd(zyx[0], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(zyx[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(zyx[2], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace kinema::model
