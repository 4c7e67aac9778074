#include "msgs/smpl_kinematics.h"

#include <cmath>

namespace kinema::msgs {
namespace {

using Vector3 = std::array<double, 3>;
using Matrix3 = std::array<double, 9>;  // row-major

// The rotation matrix of quaternion q = (w, x, y, z), normalised first.
Matrix3 RotationOf(const float* q) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (norm == 0.0) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  w /= norm;
  x /= norm;
  y /= norm;
  z /= norm;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

Matrix3 Multiply(const Matrix3& a, const Matrix3& b) {
  Matrix3 c{};
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      c[3 * r + k] = a[3 * r] * b[k] + a[3 * r + 1] * b[3 + k] + a[3 * r + 2] * b[6 + k];
    }
  }
  return c;
}

Vector3 Apply(const Matrix3& m, const std::array<double, 3>& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

}  // namespace

std::array<float, 3 * kSmplJointCount> SmplForwardKinematics(
    const std::array<float, 3>& root_translation, const std::array<float, 4>& root_orientation,
    const std::array<float, 4 * kSmplJointCount>& local_rotations, const SmplOffsets& offsets) {
  std::array<Vector3, kSmplJointCount> p;
  std::array<Matrix3, kSmplJointCount> g;
  p[0] = {root_translation[0], root_translation[1], root_translation[2]};
  g[0] = RotationOf(root_orientation.data());
  for (int j = 1; j < kSmplJointCount; ++j) {
    const int parent = kSmplParents[j];
    const Vector3 bone = Apply(g[parent], offsets[j]);
    for (int k = 0; k < 3; ++k) p[j][k] = p[parent][k] + bone[k];
    g[j] = Multiply(g[parent], RotationOf(&local_rotations[4 * j]));
  }
  std::array<float, 3 * kSmplJointCount> positions;
  for (int j = 0; j < kSmplJointCount; ++j) {
    for (int k = 0; k < 3; ++k) positions[3 * j + k] = static_cast<float>(p[j][k]);
  }
  return positions;
}

}  // namespace kinema::msgs
