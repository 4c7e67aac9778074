#include "model/motion/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "model/motion/features.h"
#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

// A motion turning at a constant rate about a fixed axis and moving at constant speed: slerp and
// lerp reproduce it exactly at any in-between time, so resampling has a closed-form answer.
constexpr double kTurn = 0.05;  // rad per input frame
SmplPose Uniform(double t) {
  SmplPose pose;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, -0.2).normalized();
  for (int j = 0; j < kJointCount; ++j) {
    pose.local_rotations[j] = Eigen::AngleAxisd(kTurn * t * (1 + j % 3), axis).toRotationMatrix();
    pose.positions[j] = Eigen::Vector3d(0.01 * t, 1.0 + 0.001 * j, -0.02 * t);
  }
  pose.root_position = pose.positions[0];
  pose.fk_positions = pose.positions;
  SyncQuaternions(&pose);
  return pose;
}

std::vector<SmplPose> UniformMotion(int frames) {
  std::vector<SmplPose> poses;
  for (int i = 0; i < frames; ++i) poses.push_back(Uniform(i));
  return poses;
}

TEST(ResampleTest, IntegerRatiosCopyEveryNthFrameExactly) {
  const std::vector<SmplPose> in = UniformMotion(10);
  const std::vector<SmplPose> out = ResampleMotion(in, 120.0, 30.0);
  ASSERT_EQ(out.size(), 3u);  // frames 0, 4, 8 (frame 9 is past the last 30 fps instant)
  for (size_t k = 0; k < out.size(); ++k) {
    for (int j = 0; j < kJointCount; ++j) {
      EXPECT_EQ(out[k].local_rotations[j], in[4 * k].local_rotations[j]);
      EXPECT_EQ(out[k].positions[j], in[4 * k].positions[j]);
    }
  }
  EXPECT_EQ(ResampleMotion(in, 60.0, 30.0).size(), 5u);
  EXPECT_EQ(ResampleMotion(in, 30.0, 30.0).size(), 10u);
  EXPECT_EQ(ResampleMotion(UniformMotion(2575), 120.0, 30.0).size(), 644u);
}

TEST(ResampleTest, InBetweenFramesFollowTheMotion) {
  const std::vector<SmplPose> in = UniformMotion(25);
  for (const double fps_out : {60.0, 50.0, 47.0}) {
    const std::vector<SmplPose> out = ResampleMotion(in, 30.0, fps_out);
    EXPECT_EQ(out.size(), static_cast<size_t>(std::floor(24 * fps_out / 30.0 + 1e-9)) + 1);
    for (size_t k = 0; k < out.size(); ++k) {
      const SmplPose expected = Uniform(static_cast<double>(k) * 30.0 / fps_out);
      for (int j = 0; j < kJointCount; ++j) {
        EXPECT_LT(RotationAngleBetween(out[k].local_rotations[j], expected.local_rotations[j]),
                  1e-12)
            << fps_out << " " << k << " " << j;
        EXPECT_LT((out[k].positions[j] - expected.positions[j]).norm(), 1e-14);
        EXPECT_LT((out[k].local_quaternions[j].toRotationMatrix() - out[k].local_rotations[j])
                      .cwiseAbs()
                      .maxCoeff(),
                  1e-15);
      }
      EXPECT_LT((out[k].root_position - expected.root_position).norm(), 1e-14);
      EXPECT_EQ(out[k].root_orientation, out[k].local_rotations[0]);
    }
  }
}

TEST(ResampleTest, SlerpTakesTheShortArcAcrossTheQuaternionSignFlip) {
  // Two frames 20 deg apart whose quaternions have opposite signs: the midpoint is 10 deg from
  // each, not on the long way round.
  std::vector<SmplPose> in(2);
  in[0].local_rotations[4] = RotationY(M_PI - 0.17);
  in[1].local_rotations[4] = RotationY(-M_PI + 0.18);
  for (SmplPose& p : in) SyncQuaternions(&p);
  const std::vector<SmplPose> out = ResampleMotion(in, 1.0, 2.0);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_NEAR(RotationAngleBetween(in[0].local_rotations[4], in[1].local_rotations[4]), 0.35,
              1e-12);
  EXPECT_NEAR(RotationAngleBetween(out[1].local_rotations[4], in[0].local_rotations[4]), 0.175,
              1e-12);
  EXPECT_NEAR(RotationAngleBetween(out[1].local_rotations[4], in[1].local_rotations[4]), 0.175,
              1e-12);
}

TEST(ResampleTest, BadArgumentsAreClearErrors) {
  const std::vector<SmplPose> two = UniformMotion(2);
  EXPECT_THROW(ResampleMotion({}, 30.0, 30.0), CodecError);
  for (const double bad : {0.0, -30.0, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(ResampleMotion(two, bad, 30.0), CodecError) << bad;
    EXPECT_THROW(ResampleMotion(two, 30.0, bad), CodecError) << bad;
  }
  EXPECT_THROW(ResampleMotion(two, 1.0, 1e9), CodecError);  // 1e9 frames: refused, not allocated
  EXPECT_EQ(ResampleMotion({Uniform(0)}, 120.0, 30.0).size(), 1u);
}

}  // namespace
}  // namespace kinema::model
