#include "model/motion/smpl_body.h"

#include <gtest/gtest.h>

#include <cmath>

#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

using msgs::kSmplParents;

JointRotations Posed(double phase) {
  JointRotations r;
  for (int j = 0; j < kJointCount; ++j) {
    const Eigen::Vector3d aa(0.3 * std::sin(phase + j), 0.5 * std::cos(2 * phase + 0.3 * j),
                             0.2 * std::sin(3 * phase - j));
    r[j] = MatrixFromAxisAngle(aa);
  }
  return r;
}

TEST(SmplBodyTest, RestPoseForwardKinematicsAddsTheOffsets) {
  const Skeleton s = NeutralSkeleton();
  JointRotations identity;
  identity.fill(Eigen::Matrix3d::Identity());
  JointPositions p;
  const Eigen::Vector3d root(0.5, 1.0, -2.0);
  ForwardKinematics(s, root, identity, &p);
  // Hand-worked: left ankle = pelvis + hip + knee + ankle offsets.
  const Eigen::Vector3d ankle =
      root + s.offsets[msgs::kLeftHip] + s.offsets[msgs::kLeftKnee] + s.offsets[msgs::kLeftAnkle];
  EXPECT_LT((p[msgs::kLeftAnkle] - ankle).norm(), 1e-15);
  EXPECT_EQ(p[0], root);
  EXPECT_NEAR(s.offsets[msgs::kLeftKnee].y(), -0.375199, 1e-12);
}

TEST(SmplBodyTest, HipFlexedNinetyDegreesSwingsTheLegForward) {
  // Rotating the left hip by -90 deg about x maps (x, y, z) to (x, z, -y): the leg's -y offsets
  // become +z, so the knee and the ankle swing forward (the body faces +Z).
  const Skeleton s = NeutralSkeleton();
  JointRotations r;
  r.fill(Eigen::Matrix3d::Identity());
  r[msgs::kLeftHip] = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  JointPositions p;
  JointRotations g;
  ForwardKinematics(s, Eigen::Vector3d::Zero(), r, &p, &g);
  const Eigen::Vector3d hip = p[msgs::kLeftHip];
  const Eigen::Vector3d knee = s.offsets[msgs::kLeftKnee];
  EXPECT_LT((p[msgs::kLeftKnee] - hip - Eigen::Vector3d(knee.x(), knee.z(), -knee.y())).norm(),
            1e-15);
  EXPECT_GT(p[msgs::kLeftAnkle].z(), 0.7);
  EXPECT_LT((g[msgs::kLeftFoot] - r[msgs::kLeftHip]).norm(), 1e-15);
}

TEST(SmplBodyTest, MeasureSkeletonInvertsForwardKinematics) {
  Skeleton body = NeutralSkeleton();
  for (int j = 1; j < kJointCount; ++j) body.offsets[j] *= 1.0 + 0.01 * j;  // a different body
  for (double phase : {0.0, 0.7, 2.5}) {
    SmplPose pose;
    pose.local_rotations = Posed(phase);
    ForwardKinematics(body, Eigen::Vector3d(1, 0.9, 3), pose.local_rotations, &pose.positions);
    const Skeleton measured = MeasureSkeleton(pose);
    for (int j = 1; j < kJointCount; ++j) {
      EXPECT_LT((measured.offsets[j] - body.offsets[j]).norm(), 1e-14) << j;
    }
    EXPECT_EQ(measured.offsets[0], NeutralSkeleton().offsets[0]);
  }
}

TEST(SmplBodyTest, MirrorIsAnInvolutionAndCommutesWithForwardKinematics) {
  SmplPose pose;
  pose.local_rotations = Posed(1.3);
  pose.root_position = Eigen::Vector3d(0.4, 0.95, -1.2);
  const Skeleton s = NeutralSkeleton();
  ForwardKinematics(s, pose.root_position, pose.local_rotations, &pose.positions);
  pose.fk_positions = pose.positions;
  SyncQuaternions(&pose);

  const SmplPose twice = MirrorPose(MirrorPose(pose));
  for (int j = 0; j < kJointCount; ++j) {
    EXPECT_LT((twice.local_rotations[j] - pose.local_rotations[j]).norm(), 1e-15);
    EXPECT_LT((twice.positions[j] - pose.positions[j]).norm(), 1e-15);
  }
  // FK of the mirrored rotations on the mirrored skeleton = the mirrored positions.
  const SmplPose m = MirrorPose(pose);
  Skeleton mirrored_skeleton;
  for (int j = 0; j < kJointCount; ++j) {
    mirrored_skeleton.offsets[j] =
        Eigen::Vector3d(-1, 1, 1).cwiseProduct(s.offsets[msgs::kSmplMirror[j]]);
  }
  JointPositions fk;
  ForwardKinematics(mirrored_skeleton, m.root_position, m.local_rotations, &fk);
  for (int j = 0; j < kJointCount; ++j) {
    EXPECT_LT((fk[j] - m.positions[j]).norm(), 1e-14) << j;
    EXPECT_NEAR(m.positions[j].x(), -pose.positions[msgs::kSmplMirror[j]].x(), 1e-15);
  }
  EXPECT_EQ(m.root_orientation, m.local_rotations[0]);
  EXPECT_LT((m.local_quaternions[3].toRotationMatrix() - m.local_rotations[3]).norm(), 1e-14);
}

TEST(SmplBodyTest, DefaultPoseIsTheRestPoseAtTheOrigin) {
  const SmplPose pose;
  for (int j = 0; j < kJointCount; ++j) {
    EXPECT_EQ(pose.local_rotations[j], Eigen::Matrix3d::Identity());
    EXPECT_EQ(pose.local_quaternions[j].coeffs(), Eigen::Quaterniond::Identity().coeffs());
    EXPECT_EQ(pose.positions[j], Eigen::Vector3d::Zero());
  }
  EXPECT_EQ(kSmplParents[0], -1);
}

}  // namespace
}  // namespace kinema::model
