// SmplForwardKinematics: the rest pose adds up the neutral offsets, another skeleton's its own; a
// posed body keeps its root and every bone length; known rotations move the joints where they
// must; joint 0's local entry is not read and quaternions need not be unit.
#include "msgs/smpl_kinematics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace kinema::msgs {
namespace {

using Positions = std::array<float, 3 * kSmplJointCount>;
using Rotations = std::array<float, 4 * kSmplJointCount>;

Rotations Identities() {
  Rotations r{};
  for (int j = 0; j < kSmplJointCount; ++j) r[4 * j] = 1.0f;
  return r;
}

// Each joint turned about its own axis by its own angle (not unit-normalised on purpose: the
// function normalises).
Rotations SomePose() {
  Rotations r{};
  for (int j = 0; j < kSmplJointCount; ++j) {
    const double ax = std::sin(1.0 + j), ay = std::cos(2.0 * j), az = std::sin(0.5 * j + 0.3);
    const double n = std::sqrt(ax * ax + ay * ay + az * az);
    const double half = 0.6 * std::sin(0.7 * j + 0.2);
    const double s = std::sin(half) / n;
    r[4 * j + 0] = static_cast<float>(std::cos(half));
    r[4 * j + 1] = static_cast<float>(s * ax);
    r[4 * j + 2] = static_cast<float>(s * ay);
    r[4 * j + 3] = static_cast<float>(s * az);
  }
  return r;
}

double Distance(const Positions& p, int a, int b) {
  const double dx = p[3 * a] - p[3 * b], dy = p[3 * a + 1] - p[3 * b + 1],
               dz = p[3 * a + 2] - p[3 * b + 2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

double RestLength(int j) {
  const auto& o = kSmplRestOffsets[j];
  return std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
}

TEST(SmplKinematicsTest, TheRestPoseAddsUpTheNeutralOffsets) {
  const std::array<float, 3> root = {0.5f, 0.9f, -1.25f};
  const Positions p = SmplForwardKinematics(root, {1, 0, 0, 0}, Identities());
  for (int j = 0; j < kSmplJointCount; ++j) {
    double expected[3] = {root[0], root[1], root[2]};
    for (int a = j; a > 0; a = kSmplParents[a]) {
      for (int k = 0; k < 3; ++k) expected[k] += kSmplRestOffsets[a][k];
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(p[3 * j + k], expected[k], 1e-6) << kSmplJointNames[j] << " " << k;
    }
  }
}

TEST(SmplKinematicsTest, AnotherSkeletonIsPosedWithItsOwnOffsets) {
  SmplOffsets taller = kSmplRestOffsets;
  for (auto& offset : taller) {
    for (double& v : offset) v *= 1.1;
  }
  const Positions neutral = SmplForwardKinematics({0, 1, 0}, {0.8f, 0.1f, -0.5f, 0.2f}, SomePose());
  const Positions p =
      SmplForwardKinematics({0, 1, 0}, {0.8f, 0.1f, -0.5f, 0.2f}, SomePose(), taller);
  for (int j = 0; j < kSmplJointCount; ++j) {
    for (int k = 0; k < 3; ++k) {
      const double root = k == 1 ? 1.0 : 0.0;
      EXPECT_NEAR(p[3 * j + k] - root, 1.1 * (neutral[3 * j + k] - root), 1e-6) << j << " " << k;
    }
  }
}

TEST(SmplKinematicsTest, APosedBodyKeepsItsRootAndItsBoneLengths) {
  const std::array<float, 3> root = {-3.5f, 0.87f, 12.0f};
  const std::array<float, 4> root_rotation = {0.8f, 0.1f, -0.5f, 0.2f};  // norm 0.97: normalised
  const Positions p = SmplForwardKinematics(root, root_rotation, SomePose());
  EXPECT_EQ(p[0], root[0]);
  EXPECT_EQ(p[1], root[1]);
  EXPECT_EQ(p[2], root[2]);
  for (int j = 1; j < kSmplJointCount; ++j) {
    EXPECT_NEAR(Distance(p, j, kSmplParents[j]), RestLength(j), 2e-6) << kSmplJointNames[j];
  }
  // Twice the quaternions, and another joint 0 entry: the same positions.
  Rotations scaled = SomePose();
  for (float& v : scaled) v *= 2.0f;
  scaled[0] = 0.3f;
  scaled[1] = 0.9f;
  const std::array<float, 4> doubled = {1.6f, 0.2f, -1.0f, 0.4f};
  const Positions q = SmplForwardKinematics(root, doubled, scaled);
  for (int i = 0; i < 3 * kSmplJointCount; ++i) EXPECT_NEAR(q[i], p[i], 1e-5) << i;
}

TEST(SmplKinematicsTest, KnownRotationsMoveTheChildrenAsTheyMust) {
  // The pelvis turned 90 degrees about +Y: x -> -z, z -> x. The left knee bent 90 degrees about
  // +X (y -> z, z -> -y): the ankle's offset turns with the root and then the knee.
  const float h = static_cast<float>(std::sqrt(0.5));
  Rotations local = Identities();
  local[4 * kLeftKnee + 0] = h;
  local[4 * kLeftKnee + 1] = h;
  const Positions p = SmplForwardKinematics({0, 1, 0}, {h, 0, h, 0}, local);
  const auto& hip = kSmplRestOffsets[kLeftHip];
  EXPECT_NEAR(p[3 * kLeftHip + 0], hip[2], 1e-6);
  EXPECT_NEAR(p[3 * kLeftHip + 1], 1.0 + hip[1], 1e-6);
  EXPECT_NEAR(p[3 * kLeftHip + 2], -hip[0], 1e-6);
  const auto& ankle = kSmplRestOffsets[kLeftAnkle];  // bent: (x, y, z) -> (x, -z, y)
  for (int k = 0; k < 3; ++k) {
    const double bent[3] = {ankle[0], -ankle[2], ankle[1]};
    const double turned[3] = {bent[2], bent[1], -bent[0]};
    EXPECT_NEAR(p[3 * kLeftAnkle + k] - p[3 * kLeftKnee + k], turned[k], 1e-6) << k;
  }
}

TEST(SmplKinematicsTest, AZeroQuaternionIsTheIdentityAndNaNStaysNaN) {
  Rotations local = Identities();
  local[4 * kRightElbow] = 0.0f;
  const Positions zero = SmplForwardKinematics({0, 0, 0}, {0, 0, 0, 0}, local);
  const Positions rest = SmplForwardKinematics({0, 0, 0}, {1, 0, 0, 0}, Identities());
  EXPECT_EQ(zero, rest);
  local[4 * kRightElbow] = std::nanf("");
  const Positions nan = SmplForwardKinematics({0, 0, 0}, {1, 0, 0, 0}, local);
  EXPECT_TRUE(std::isfinite(nan[3 * kRightElbow]));  // its own position comes from its parent
  EXPECT_TRUE(std::isnan(nan[3 * kRightWrist]));
}

}  // namespace
}  // namespace kinema::msgs
