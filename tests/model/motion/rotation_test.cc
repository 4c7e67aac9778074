#include "model/motion/rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace kinema::model {
namespace {

bool IsRotation(const Eigen::Matrix3d& r, double tolerance = 1e-12) {
  return r.allFinite() &&
         (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < tolerance &&
         std::abs(r.determinant() - 1.0) < tolerance;
}

// A deterministic spread of rotations (no RNG: the same cases on every run).
Eigen::Matrix3d Sample(int i) {
  const Eigen::Vector3d axis =
      Eigen::Vector3d(std::sin(1.3 * i + 0.2), std::cos(0.7 * i), std::sin(2.1 * i + 1.0))
          .normalized();
  const double angle = -3.1 + 6.2 * ((i * 37) % 100) / 99.0;
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

TEST(RotationTest, SixDIsTheFirstTwoRowsAndGramSchmidtInvertsIt) {
  double six[6];
  MatrixTo6d(Eigen::Matrix3d::Identity(), six);
  EXPECT_EQ(six[0], 1.0);
  EXPECT_EQ(six[1], 0.0);
  EXPECT_EQ(six[4], 1.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d r = Sample(i);
    MatrixTo6d(r, six);
    EXPECT_EQ(six[2], r(0, 2));
    EXPECT_EQ(six[3], r(1, 0));
    Eigen::Matrix3d back;
    ASSERT_TRUE(MatrixFrom6d(six, &back));
    EXPECT_LT((back - r).cwiseAbs().maxCoeff(), 1e-14) << i;
  }
}

TEST(RotationTest, GramSchmidtOfNonOrthonormalRowsByHand) {
  // a1 = (2, 0, 0) -> b1 = x; a2 = (3, 4, 0) -> minus its x part -> (0, 4, 0) -> b2 = y; b3 = z.
  const double six[6] = {2.0, 0.0, 0.0, 3.0, 4.0, 0.0};
  Eigen::Matrix3d r;
  ASSERT_TRUE(MatrixFrom6d(six, &r));
  EXPECT_LT((r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  // Rows (1, 1, 0) and (0, 1, 0): b1 = (1, 1, 0)/sqrt2, b2 = (-1, 1, 0)/sqrt2, b3 = z.
  const double tilted[6] = {1.0, 1.0, 0.0, 0.0, 1.0, 0.0};
  ASSERT_TRUE(MatrixFrom6d(tilted, &r));
  const double h = std::sqrt(0.5);
  Eigen::Matrix3d expected;
  expected << h, h, 0, -h, h, 0, 0, 0, 1;
  EXPECT_LT((r - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(RotationTest, DegenerateSixDFallsBackToAProperRotation) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    double six[6];
    const char* what;
  };
  const Case cases[] = {
      {{0, 0, 0, 0, 0, 0}, "all zero"},
      {{0, 0, 0, 0, 1, 0}, "zero first row"},
      {{1, 0, 0, 0, 0, 0}, "zero second row"},
      {{0.3, -0.2, 0.9, 0.6, -0.4, 1.8}, "parallel rows"},
      {{0.3, -0.2, 0.9, -0.3, 0.2, -0.9}, "anti-parallel rows"},
      {{1e-9, 0, 0, 0, 1, 0}, "first row below the threshold"},
      {{nan, 0, 0, 0, 1, 0}, "NaN"},
      {{inf, 0, 0, 0, 1, 0}, "Inf in the first row"},
      {{1, 0, 0, 0, -inf, 0}, "Inf in the second row"},
  };
  for (const Case& c : cases) {
    Eigen::Matrix3d r;
    EXPECT_FALSE(MatrixFrom6d(c.six, &r)) << c.what;
    EXPECT_TRUE(IsRotation(r)) << c.what << "\n" << r;
  }
  // The documented fallback: zero first row -> x; second row parallel to x -> the axis least
  // aligned with x (y, the first of y and z) -> identity.
  Eigen::Matrix3d r;
  const double zero[6] = {0, 0, 0, 0, 0, 0};
  MatrixFrom6d(zero, &r);
  EXPECT_EQ(r, Eigen::Matrix3d::Identity());
  // A good first row is kept when only the second is degenerate.
  const double parallel[6] = {0, 0, 2, 0, 0, 5};
  MatrixFrom6d(parallel, &r);
  EXPECT_LT((r.row(0) - Eigen::RowVector3d(0, 0, 1)).norm(), 1e-15);
}

TEST(RotationTest, HeadingOfAYawIsMinusTheYawAndRemovingItZeroesR02) {
  for (const double yaw : {0.0, 0.4, -1.2, 3.0, -3.0}) {
    EXPECT_NEAR(HeadingAngle(RotationY(yaw)), -yaw, 1e-15) << yaw;
  }
  // RotationY by hand: +90 deg turns +Z into +X.
  EXPECT_LT((RotationY(M_PI / 2) * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(),
            1e-15);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d r = Sample(i);
    const Eigen::Matrix3d free = RotationY(HeadingAngle(r)) * r;
    EXPECT_NEAR(free(0, 2), 0.0, 1e-15) << i;
    // A yaw on top of a heading-free rotation comes back as its heading (for R(2,2) > 0).
    if (free(2, 2) > 0.1) {
      EXPECT_NEAR(HeadingAngle(RotationY(0.5) * free), -0.5, 1e-12) << i;
    }
  }
  // Facing straight up: both arguments of atan2 are 0, and the heading is 0, not NaN.
  const Eigen::Matrix3d up =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(HeadingAngle(up), 0.0, 1e-15);
}

TEST(RotationTest, RotationXAndZTurnTheAxesByHand) {
  // +90 deg about +X turns +Y into +Z; +90 deg about +Z turns +X into +Y.
  EXPECT_LT((RotationX(M_PI / 2) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(),
            1e-15);
  EXPECT_LT((RotationZ(M_PI / 2) * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(),
            1e-15);
  for (const double angle : {0.0, 0.3, -1.1, 2.5, -3.0}) {
    const double c = std::cos(angle), s = std::sin(angle);
    Eigen::Matrix3d x, z;
    x << 1, 0, 0, 0, c, -s, 0, s, c;
    z << c, -s, 0, s, c, 0, 0, 0, 1;
    EXPECT_LT((RotationX(angle) - x).cwiseAbs().maxCoeff(), 1e-15) << angle;
    EXPECT_LT((RotationZ(angle) - z).cwiseAbs().maxCoeff(), 1e-15) << angle;
    EXPECT_TRUE(IsRotation(RotationX(angle))) << angle;
    EXPECT_TRUE(IsRotation(RotationZ(angle))) << angle;
    // Each keeps its own axis: the entries off the axis are exact zeros (the one on it is
    // (1 - c) + c, within an ulp of 1).
    const Eigen::Vector3d x_axis = RotationX(angle) * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d z_axis = RotationZ(angle) * Eigen::Vector3d::UnitZ();
    EXPECT_EQ(x_axis.y(), 0.0) << angle;
    EXPECT_EQ(x_axis.z(), 0.0) << angle;
    EXPECT_NEAR(x_axis.x(), 1.0, 2e-16) << angle;
    EXPECT_EQ(z_axis.x(), 0.0) << angle;
    EXPECT_EQ(z_axis.y(), 0.0) << angle;
    EXPECT_NEAR(z_axis.z(), 1.0, 2e-16) << angle;
  }
}

TEST(RotationTest, RotationXAndZAreEigensAngleAxisBitForBit) {
  for (int i = 0; i < 400; ++i) {
    const double angle = -7.0 + 14.0 * i / 399.0;
    const Eigen::Matrix3d x = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d z = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d rx = RotationX(angle), rz = RotationZ(angle);
    for (int k = 0; k < 9; ++k) {
      EXPECT_EQ(std::signbit(rx.data()[k]), std::signbit(x.data()[k])) << angle << " " << k;
      EXPECT_EQ(std::signbit(rz.data()[k]), std::signbit(z.data()[k])) << angle << " " << k;
    }
    EXPECT_EQ(rx, x) << angle;
    EXPECT_EQ(rz, z) << angle;
  }
}

TEST(RotationTest, MinusTheHeadingIsTheYawOfTheForwardAxis) {
  // The heading counted positive to the left (+Z toward +X) is atan2 of the forward axis's x
  // and z, and negating HeadingAngle gives exactly that number.
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d r = Sample(i);
    const Eigen::Vector3d forward = r.col(2);
    EXPECT_EQ(-HeadingAngle(r), std::atan2(forward.x(), forward.z())) << i;
  }
  EXPECT_NEAR(-HeadingAngle(RotationY(0.7)), 0.7, 1e-15);
}

TEST(RotationTest, AxisAngleAgreesWithEigenAndRoundTrips) {
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d aa =
        Eigen::AngleAxisd(Sample(i)).angle() * Eigen::AngleAxisd(Sample(i)).axis();
    const Eigen::Matrix3d ours = MatrixFromAxisAngle(aa);
    const Eigen::Matrix3d eigen = Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix();
    EXPECT_LT((ours - eigen).cwiseAbs().maxCoeff(), 1e-14) << i;
    EXPECT_LT((MatrixFromAxisAngle(AxisAngleFromMatrix(ours)) - ours).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LE(AxisAngleFromMatrix(ours).norm(), M_PI + 1e-12);
  }
  EXPECT_EQ(MatrixFromAxisAngle(Eigen::Vector3d::Zero()), Eigen::Matrix3d::Identity());
  EXPECT_EQ(AxisAngleFromMatrix(Eigen::Matrix3d::Identity()), Eigen::Vector3d::Zero());
  // Tiny angles stay accurate (first-order branch).
  const Eigen::Vector3d tiny(1e-13, -2e-13, 3e-13);
  EXPECT_LT((AxisAngleFromMatrix(MatrixFromAxisAngle(tiny)) - tiny).norm(), 1e-20);
}

TEST(RotationTest, QuaternionsHavePositiveWAndMatchTheMatrix) {
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d r = Sample(i);
    const Eigen::Quaterniond q = QuaternionFromMatrix(r);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((q.toRotationMatrix() - r).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(RotationTest, SlerpHitsItsEndsAndHalvesTheAngle) {
  const Eigen::Quaterniond a = QuaternionFromMatrix(Sample(3));
  const Eigen::Quaterniond b = QuaternionFromMatrix(Sample(8));
  EXPECT_LT(RotationAngleBetween(Slerp(a, b, 0.0).toRotationMatrix(), a.toRotationMatrix()), 1e-7);
  EXPECT_LT(RotationAngleBetween(Slerp(a, b, 1.0).toRotationMatrix(), b.toRotationMatrix()), 1e-7);
  const double total = RotationAngleBetween(a.toRotationMatrix(), b.toRotationMatrix());
  const Eigen::Matrix3d mid = Slerp(a, b, 0.5).toRotationMatrix();
  EXPECT_NEAR(RotationAngleBetween(a.toRotationMatrix(), mid), total / 2, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(mid, b.toRotationMatrix()), total / 2, 1e-12);
  // The sign of a quaternion does not matter: the shorter arc is taken either way.
  Eigen::Quaterniond minus_b = b;
  minus_b.coeffs() = -b.coeffs();
  EXPECT_LT(RotationAngleBetween(Slerp(a, minus_b, 0.5).toRotationMatrix(), mid), 1e-12);
  // By hand: halfway between identity and 90 deg about Y is 45 deg about Y.
  const Eigen::Quaterniond yaw90(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
  EXPECT_LT(
      (Slerp(Eigen::Quaterniond::Identity(), yaw90, 0.5).toRotationMatrix() - RotationY(M_PI / 4))
          .cwiseAbs()
          .maxCoeff(),
      1e-15);
  // Identical and nearly identical inputs: no division by zero.
  EXPECT_TRUE(IsRotation(Slerp(a, a, 0.3).toRotationMatrix()));
  const Eigen::Quaterniond close =
      a * Eigen::Quaterniond(Eigen::AngleAxisd(1e-12, Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(IsRotation(Slerp(a, close, 0.3).toRotationMatrix()));
}

TEST(RotationTest, EulerZyxIsRzRyRxAndRoundTripsIncludingGimbalLock) {
  // By hand: z = 90 deg alone maps x to y.
  EXPECT_LT((MatrixFromEulerZyx(Eigen::Vector3d(M_PI / 2, 0, 0)) * Eigen::Vector3d::UnitX() -
             Eigen::Vector3d::UnitY())
                .norm(),
            1e-15);
  const Eigen::Vector3d zyx(0.3, -0.5, 1.1);
  const Eigen::Matrix3d expected =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LT((MatrixFromEulerZyx(zyx) - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((EulerZyxFromMatrix(expected) - zyx).norm(), 1e-14);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d r = Sample(i);
    EXPECT_LT((MatrixFromEulerZyx(EulerZyxFromMatrix(r)) - r).cwiseAbs().maxCoeff(), 1e-13) << i;
  }
  for (const double y : {M_PI / 2, -M_PI / 2}) {
    const Eigen::Matrix3d locked = MatrixFromEulerZyx(Eigen::Vector3d(0.4, y, 0.9));
    const Eigen::Vector3d angles = EulerZyxFromMatrix(locked);
    EXPECT_EQ(angles[2], 0.0);
    EXPECT_LT((MatrixFromEulerZyx(angles) - locked).cwiseAbs().maxCoeff(), 1e-7);
  }
}

}  // namespace
}  // namespace kinema::model
