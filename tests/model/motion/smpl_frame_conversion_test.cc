// PoseToSmplFrame on real motion decoded as the generation node decodes the model's output (a
// StreamingDecoder on the neutral skeleton, one latent of 4 frames at a time): every frame's pos
// is the forward kinematics of its own root_pos, root_rot and rot on the neutral skeleton,
// pos[0] is root_pos exactly and every bone keeps its rest length through the clip; the model's
// position channels do not reach the wire, but the neutral body stands where the decoded body
// stood (NeutralSkeletonLift). Frames made from a motion file carry the clip's own rigid body.
// SmplFrameToPose reads the frame back.
#include "model/motion/smpl_frame_conversion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "model/motion/features.h"
#include "model/motion/motion_codec.h"
#include "model/motion/motion_input.h"
#include "msgs/smpl_kinematics.h"

namespace kinema::model {
namespace {

const std::string kClip = std::string(KINEMA_SHARED_DIR) + "/data/clip_000000_272.npy";

Eigen::Vector3d PositionOf(const msgs::SmplFrame& frame, int j) {
  return Eigen::Vector3d(frame.joint_positions[3 * j], frame.joint_positions[3 * j + 1],
                         frame.joint_positions[3 * j + 2]);
}

Eigen::Matrix3d MatrixOf(const float* q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

double Lowest(const JointPositions& p) {
  double lowest = p[0].y();
  for (const Eigen::Vector3d& v : p) lowest = std::min(lowest, v.y());
  return lowest;
}

// The clip's frames as the generation node makes them (the root lifted by frame 0's
// NeutralSkeletonLift), and the decoded poses beside them.
void DecodeLikeTheGenerationNode(std::vector<SmplPose>* poses,
                                 std::vector<msgs::SmplFrame>* frames) {
  const FeatureMatrix features = ReadFeatures(kClip);
  StreamingDecoder decoder(DecoderConfig{NeutralSkeleton(), false});
  std::vector<SmplPose> chunk;
  double lift = 0.0;
  for (int64_t start = 0; start < features.rows(); start += 4) {
    const int64_t n = std::min<int64_t>(4, features.rows() - start);
    decoder.DecodeChunk(features.middleRows(start, n), &chunk);
    for (SmplPose& pose : chunk) {
      if (poses->empty()) lift = NeutralSkeletonLift(pose);
      pose.root_position.y() += lift;
      msgs::SmplFrame frame;
      PoseToSmplFrame(pose, &frame);
      poses->push_back(pose);
      frames->push_back(frame);
    }
  }
}

TEST(SmplFrameConversionTest, RealFramesArePosedNeutralSkeletons) {
  std::vector<SmplPose> poses;
  std::vector<msgs::SmplFrame> frames;
  DecodeLikeTheGenerationNode(&poses, &frames);
  ASSERT_GT(frames.size(), 1000u);
  const Skeleton neutral = NeutralSkeleton();
  std::vector<double> shortest(kJointCount, std::numeric_limits<double>::infinity());
  std::vector<double> longest(kJointCount, 0.0);
  double fk_error = 0.0;       // pos against an independent FK of the frame's own fields, m
  double channel_error = 0.0;  // the model's position channels against pos, m
  for (size_t i = 0; i < frames.size(); ++i) {
    const msgs::SmplFrame& f = frames[i];
    for (int k = 0; k < 3; ++k) ASSERT_EQ(f.joint_positions[k], f.root_translation[k]) << i;
    EXPECT_EQ(f.joint_positions, msgs::SmplForwardKinematics(f.root_translation, f.root_orientation,
                                                             f.local_rotations));
    JointRotations rotations;
    rotations[0] = MatrixOf(f.root_orientation.data());
    for (int j = 1; j < kJointCount; ++j) rotations[j] = MatrixOf(&f.local_rotations[4 * j]);
    JointPositions fk;
    const Eigen::Vector3d root(f.root_translation[0], f.root_translation[1], f.root_translation[2]);
    ForwardKinematics(neutral, root, rotations, &fk);
    for (int j = 0; j < kJointCount; ++j) {
      fk_error = std::max(fk_error, (fk[j] - PositionOf(f, j)).norm());
      channel_error = std::max(channel_error, (poses[i].positions[j] - PositionOf(f, j)).norm());
      if (j == 0) continue;
      const double bone = (PositionOf(f, j) - PositionOf(f, msgs::kSmplParents[j])).norm();
      shortest[j] = std::min(shortest[j], bone);
      longest[j] = std::max(longest[j], bone);
    }
  }
  EXPECT_LT(fk_error, 1e-5);
  for (int j = 1; j < kJointCount; ++j) {
    EXPECT_NEAR(shortest[j], neutral.offsets[j].norm(), 1e-5) << msgs::kSmplJointNames[j];
    EXPECT_NEAR(longest[j], neutral.offsets[j].norm(), 1e-5) << msgs::kSmplJointNames[j];
  }
  // The clip's own body differs from the neutral one by centimetres: had the position channels
  // gone on the wire, this test would see them.
  EXPECT_GT(channel_error, 0.01);
}

TEST(SmplFrameConversionTest, TheLiftStandsTheNeutralSkeletonWhereTheDecodedBodyStood) {
  const FeatureMatrix features = ReadFeatures(kClip);
  const std::vector<SmplPose> decoded =
      DecodeSequence(features.topRows(1), DecoderConfig{NeutralSkeleton(), false});
  SmplPose pose = decoded[0];
  const double lift = NeutralSkeletonLift(pose);
  // The clip's subject is taller than the neutral body: at the decoded root height the neutral
  // feet would float by centimetres.
  EXPECT_LT(lift, -0.03);
  pose.root_position.y() += lift;
  msgs::SmplFrame frame;
  PoseToSmplFrame(pose, &frame);
  JointPositions sent;
  for (int j = 0; j < kJointCount; ++j) sent[j] = PositionOf(frame, j);
  EXPECT_NEAR(Lowest(sent), Lowest(pose.positions), 1e-5);
  EXPECT_NEAR(NeutralSkeletonLift(pose), 0.0, 1e-9);  // lifted once, nothing more to lift
}

TEST(SmplFrameConversionTest, MotionFileFramesCarryTheClipsOwnRigidBody) {
  // LoadMotion (kinema_retarget batch, the retarget tests): the clip's subject, measured at its
  // first frame, posed by each frame's rotations; the position channels of real data are that
  // rigid body, so the frames match them.
  const std::vector<msgs::SmplFrame> frames = LoadMotion(kClip).frames;
  const std::vector<SmplPose> decoded =
      DecodeSequence(ReadFeatures(kClip), DecoderConfig{NeutralSkeleton(), false});
  ASSERT_EQ(frames.size(), (decoded.size() + 1) / 2);  // 60 fps -> 30: every second frame
  std::vector<double> shortest(kJointCount, std::numeric_limits<double>::infinity());
  std::vector<double> longest(kJointCount, 0.0);
  double channel_error = 0.0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const msgs::SmplFrame& f = frames[i];
    for (int k = 0; k < 3; ++k) ASSERT_EQ(f.joint_positions[k], f.root_translation[k]) << i;
    for (int j = 0; j < kJointCount; ++j) {
      channel_error =
          std::max(channel_error, (decoded[2 * i].positions[j] - PositionOf(f, j)).norm());
      if (j == 0) continue;
      const double bone = (PositionOf(f, j) - PositionOf(f, msgs::kSmplParents[j])).norm();
      shortest[j] = std::min(shortest[j], bone);
      longest[j] = std::max(longest[j], bone);
    }
  }
  EXPECT_LT(channel_error, 1e-4);
  for (int j = 1; j < kJointCount; ++j) {
    EXPECT_LT(longest[j] - shortest[j], 1e-5) << msgs::kSmplJointNames[j];
  }
  // Not the neutral body: the subject's thigh is longer.
  EXPECT_GT(longest[msgs::kLeftKnee], NeutralSkeleton().offsets[msgs::kLeftKnee].norm() + 0.01);
}

TEST(SmplFrameConversionTest, SmplFrameToPoseReadsTheFrameBack) {
  std::vector<SmplPose> poses;
  std::vector<msgs::SmplFrame> frames;
  DecodeLikeTheGenerationNode(&poses, &frames);
  for (size_t i = 0; i < frames.size(); i += 97) {
    const SmplPose back = SmplFrameToPose(frames[i]);
    EXPECT_LT((back.root_position - poses[i].root_position).norm(), 1e-5) << i;
    for (int j = 0; j < kJointCount; ++j) {
      EXPECT_LT((back.local_rotations[j] - poses[i].local_rotations[j]).norm(), 1e-6) << i;
      EXPECT_EQ(back.positions[j], PositionOf(frames[i], j)) << i;
    }
    msgs::SmplFrame again;
    PoseToSmplFrame(back, &again);
    for (int k = 0; k < 3 * kJointCount; ++k) {
      EXPECT_NEAR(again.joint_positions[k], frames[i].joint_positions[k], 1e-6) << i;
    }
  }
}

}  // namespace
}  // namespace kinema::model
