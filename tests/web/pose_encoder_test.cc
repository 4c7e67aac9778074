// The per-frame binary messages (web/README.md, "robot_pose" and "smpl_pose"), read back with
// the README's layout: every body's pose is MuJoCo's forward kinematics of the frame, and the
// SMPL skeleton is turned into the robot's axes.
#include "web/pose_encoder.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "tests/web/web_test_support.h"

namespace kinema::web {
namespace {

// A frame of `robot` at a random configuration within its limits, and the qpos it stands for,
// made from the description's joint names (not from RobotModel::FrameToQpos).
msgs::RobotFrame RandomFrame(const retarget::RobotModel& robot, std::mt19937* random,
                             std::vector<double>* qpos) {
  const mjModel& m = robot.model();
  const msgs::RobotDescription description = robot.Describe();
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  msgs::RobotFrame frame;
  frame.stream = "random";
  frame.frame = 17;
  frame.residual = 0.0125f;
  frame.model_hash = description.model_hash;
  frame.root_position = {unit(*random) - 0.5f, unit(*random) - 0.5f, 0.5f + unit(*random)};
  float norm = 0;
  for (float& q : frame.root_orientation) {
    q = normal(*random);
    norm += q * q;
  }
  for (float& q : frame.root_orientation) q /= std::sqrt(norm);
  qpos->assign(m.qpos0, m.qpos0 + m.nq);
  const int root_joint = m.body_jntadr[robot.root_body_id()];
  EXPECT_EQ(m.jnt_type[root_joint], mjJNT_FREE);
  const int root = m.jnt_qposadr[root_joint];
  for (int k = 0; k < 3; ++k) (*qpos)[root + k] = frame.root_position[k];
  for (int k = 0; k < 4; ++k) (*qpos)[root + 3 + k] = frame.root_orientation[k];
  for (size_t i = 0; i < description.joint_names.size(); ++i) {
    const float lower = std::max(description.lower_limits[i], -3.0f);
    const float upper = std::min(description.upper_limits[i], 3.0f);
    const float q = lower + (upper - lower) * unit(*random);
    frame.joint_positions.push_back(q);
    frame.joint_velocities.push_back(0.0f);
    const int joint = mj_name2id(&m, mjOBJ_JOINT, description.joint_names[i].c_str());
    EXPECT_GE(joint, 0) << description.joint_names[i];
    (*qpos)[m.jnt_qposadr[joint]] = q;
  }
  return frame;
}

void ExpectPosesOf(const mjModel& m, const std::vector<double>& qpos,
                   const testing::RobotPoseMessage& pose) {
  retarget::UniqueMjData data = retarget::MakeData(m);
  std::copy(qpos.begin(), qpos.end(), data->qpos);
  mj_kinematics(&m, data.get());
  ASSERT_EQ(pose.bodies, static_cast<uint32_t>(m.nbody - 1));
  ASSERT_EQ(pose.poses.size(), static_cast<size_t>(m.nbody - 1));
  for (int b = 1; b < m.nbody; ++b) {
    const std::array<float, 7>& p = pose.poses[b - 1];
    for (int k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(p[k], static_cast<float>(data->xpos[3 * b + k])) << "body " << b;
    }
    for (int k = 0; k < 4; ++k) {
      EXPECT_FLOAT_EQ(p[3 + k], static_cast<float>(data->xquat[4 * b + k])) << "body " << b;
    }
  }
}

TEST(WebPoseTest, RobotPoseIsTheForwardKinematicsOfTheFrame) {
  for (const retarget::RobotModel* robot : {&testing::G1(), &testing::Humanoid()}) {
    PoseEncoder encoder(*robot);
    std::mt19937 random(42);
    for (int trial = 0; trial < 5; ++trial) {
      std::vector<double> qpos;
      const msgs::RobotFrame frame = RandomFrame(*robot, &random, &qpos);
      const std::string bytes = encoder.RobotPose(frame);
      const testing::RobotPoseMessage pose = testing::ParseRobotPose(bytes);
      EXPECT_EQ(pose.frame, 17u);
      EXPECT_EQ(pose.stream, "random");
      EXPECT_EQ(pose.stream_bytes, 6u);
      EXPECT_FLOAT_EQ(pose.residual, 0.0125f);
      EXPECT_EQ(bytes.size(), 20u + 8u + 28u * (robot->model().nbody - 1));
      ExpectPosesOf(robot->model(), qpos, pose);
      // The root body is where the frame puts it.
      const std::array<float, 7>& root = pose.poses[robot->root_body_id() - 1];
      for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(root[k], frame.root_position[k]);
    }
  }
}

TEST(WebPoseTest, RestPoseIsTheModelsQpos0OnStreamEmpty) {
  const retarget::RobotModel& robot = testing::G1();
  PoseEncoder encoder(robot);
  std::mt19937 random(1);
  std::vector<double> ignored;
  encoder.RobotPose(RandomFrame(robot, &random, &ignored));  // the encoder's data moved away
  const testing::RobotPoseMessage rest = testing::ParseRobotPose(encoder.RestPose());
  EXPECT_EQ(rest.stream, "");
  EXPECT_EQ(rest.stream_bytes, 0u);
  EXPECT_EQ(rest.frame, 0u);
  const mjModel& m = robot.model();
  ExpectPosesOf(m, std::vector<double>(m.qpos0, m.qpos0 + m.nq), rest);
}

TEST(WebPoseTest, AFrameForAnotherModelIsRefused) {
  const retarget::RobotModel& robot = testing::Humanoid();
  PoseEncoder encoder(robot);
  msgs::RobotFrame other = testing::ZeroFrame(robot, "s", 0);
  other.model_hash = "0123456789abcdef";
  EXPECT_THROW(encoder.RobotPose(other), std::invalid_argument);
  msgs::RobotFrame short_frame = testing::ZeroFrame(robot, "s", 0);
  short_frame.joint_positions.pop_back();
  short_frame.joint_velocities.pop_back();
  EXPECT_THROW(encoder.RobotPose(short_frame), std::invalid_argument);
  msgs::RobotFrame g1_frame = testing::ZeroFrame(testing::G1(), "s", 0);
  g1_frame.model_hash = "";  // no hash: the joint count still tells
  EXPECT_THROW(encoder.RobotPose(g1_frame), std::invalid_argument);
  // And a frame for it is still encoded after the refusals.
  EXPECT_NO_THROW(testing::ParseRobotPose(encoder.RobotPose(testing::ZeroFrame(robot, "s", 1))));
}

TEST(WebPoseTest, StreamIdsArePaddedToAMultipleOfFour) {
  const retarget::RobotModel& robot = testing::Humanoid();
  PoseEncoder encoder(robot);
  const size_t bodies = 28u * (robot.model().nbody - 1);
  for (const auto& [stream, padded] : std::vector<std::pair<std::string, size_t>>{
           {"", 0}, {"a", 4}, {"abcd", 4}, {"abcde", 8}, {"walk_01", 8}, {"walk_012", 8}}) {
    const std::string bytes = encoder.RobotPose(testing::ZeroFrame(robot, stream, 3));
    EXPECT_EQ(bytes.size(), 20u + padded + bodies) << stream;
    const testing::RobotPoseMessage pose = testing::ParseRobotPose(bytes);
    EXPECT_EQ(pose.stream, stream);
    EXPECT_EQ(pose.stream_bytes, stream.size());

    const std::string smpl = SmplPose(testing::SmplFrameAt(stream, 3, 0), {0, 0});
    EXPECT_EQ(smpl.size(), 20u + padded + 12u * msgs::kSmplJointCount) << stream;
    EXPECT_EQ(testing::ParseSmplPose(smpl).stream, stream);
  }
}

TEST(WebPoseTest, SmplPoseIsInTheRobotsAxesLessTheOrigin) {
  // SMPL: Y up, facing +Z. The robot: Z up, facing +X; x = smpl z, y = smpl x, z = smpl y.
  msgs::SmplFrame first = testing::SmplFrameAt("walk", 0, 0, {0.3f, 0.95f, -1.2f});
  const std::array<float, 2> origin = SmplOrigin(first);
  EXPECT_FLOAT_EQ(origin[0], -1.2f);
  EXPECT_FLOAT_EQ(origin[1], 0.3f);

  msgs::SmplFrame later = testing::SmplFrameAt("walk", 41, 2, {0.5f, 0.9f, -0.2f});
  later.joint_positions[3 * 4 + 0] = 1.0f;  // joint 4 at smpl (1, 2, 3)
  later.joint_positions[3 * 4 + 1] = 2.0f;
  later.joint_positions[3 * 4 + 2] = 3.0f;
  const testing::SmplPoseMessage pose = testing::ParseSmplPose(SmplPose(later, origin));
  EXPECT_EQ(pose.joints, static_cast<uint32_t>(msgs::kSmplJointCount));
  EXPECT_EQ(pose.frame, 41u);
  EXPECT_EQ(pose.segment, 2u);
  EXPECT_EQ(pose.stream, "walk");
  ASSERT_EQ(pose.positions.size(), static_cast<size_t>(msgs::kSmplJointCount));
  EXPECT_FLOAT_EQ(pose.positions[4][0], 3.0f - -1.2f);
  EXPECT_FLOAT_EQ(pose.positions[4][1], 1.0f - 0.3f);
  EXPECT_FLOAT_EQ(pose.positions[4][2], 2.0f) << "height is not moved";
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    const float* p = later.joint_positions.data() + 3 * j;
    EXPECT_FLOAT_EQ(pose.positions[j][0], p[2] - origin[0]) << j;
    EXPECT_FLOAT_EQ(pose.positions[j][1], p[0] - origin[1]) << j;
    EXPECT_FLOAT_EQ(pose.positions[j][2], p[1]) << j;
  }
  // The stream's first frame has its root at x = y = 0.
  const testing::SmplPoseMessage start = testing::ParseSmplPose(SmplPose(first, origin));
  EXPECT_FLOAT_EQ(start.positions[0][0], 0.0f);
  EXPECT_FLOAT_EQ(start.positions[0][1], 0.0f);
  EXPECT_FLOAT_EQ(start.positions[0][2], 0.95f);
}

}  // namespace
}  // namespace kinema::web
