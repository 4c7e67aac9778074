// kinema_convert bvh|csv on recordings the test writes with real encoded messages (two streams,
// other topics in between, frames out of order): the BVH parses back with the stream's frames and
// root path; the CSV is byte for byte what retarget's WriteRobotCsv writes for the project's
// humanoid; recordings without the topics, or with several streams and no --stream, fail with a
// message and exit status 1. Also SmplFrameToPose, the converter behind the BVH export.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/motion/bvh.h"
#include "model/motion/rotation.h"
#include "model/motion/smpl_frame_conversion.h"
#include "msgs/recording.h"
#include "msgs/topics.h"
#include "retarget/batch.h"
#include "retarget/robot_model.h"
#include "tests/support/child_process.h"

namespace kinema::model {
namespace {

using namespace std::chrono_literals;
using kinema::testing::ChildProcess;

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A walking-ish pose at frame i: the pelvis moves along +Z, the hips swing.
SmplPose PoseAt(int i) {
  SmplPose pose;
  pose.root_position = Eigen::Vector3d(0.0, 0.9, 0.04 * i);
  for (int j = 0; j < kJointCount; ++j) {
    const Eigen::Vector3d axis_angle(0.3 * std::sin(0.2 * i + j), 0.1 * j / kJointCount, 0.0);
    pose.local_rotations[j] = MatrixFromAxisAngle(axis_angle);
    pose.local_quaternions[j] = QuaternionFromAxisAngle(axis_angle);
    pose.positions[j] = pose.root_position + Eigen::Vector3d(0.0, 0.05 * j, 0.0);  // not sent
  }
  pose.root_orientation = pose.local_rotations[0];
  return pose;
}

msgs::SmplFrame SmplAt(const std::string& stream, int i) {
  msgs::SmplFrame frame;
  frame.stream = stream;
  frame.seq = frame.frame = static_cast<uint64_t>(i);
  PoseToSmplFrame(PoseAt(i), &frame);
  return frame;
}

class ConvertRecordingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/kinema-convert-recording-" + std::to_string(::getpid()) + "-" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Writes `messages` (topic, body) as a recording; its path.
  std::string Record(const std::string& name,
                     const std::vector<std::pair<std::string_view, std::string>>& messages) {
    const std::string path = dir_ + "/" + name;
    msgs::RecordingWriter writer(path);
    int64_t t = 0;
    for (const auto& [topic, body] : messages) writer.Write({std::string(topic), body, t, t++});
    return path;
  }
  // Runs kinema_convert; its exit status.
  int Convert(const std::vector<std::string>& args, std::string* output = nullptr) {
    std::vector<std::string> argv = {KINEMA_CONVERT_BIN};
    argv.insert(argv.end(), args.begin(), args.end());
    ChildProcess convert(argv);
    const int status = convert.Wait(60s);
    if (output != nullptr) *output = convert.stdout_text() + convert.stderr_text();
    return status;
  }

  std::string dir_;
};

TEST(SmplFrameToPoseTest, InvertsPoseToSmplFrame) {
  const SmplPose pose = PoseAt(7);
  msgs::SmplFrame frame;
  PoseToSmplFrame(pose, &frame);
  const SmplPose back = SmplFrameToPose(frame);
  // The frame's positions are the neutral skeleton posed by the rotations, not pose.positions.
  JointPositions posed;
  ForwardKinematics(NeutralSkeleton(), pose.root_position, pose.local_rotations, &posed);
  EXPECT_LT((back.root_position - pose.root_position).norm(), 1e-6);
  EXPECT_LT((back.root_orientation - pose.root_orientation).norm(), 1e-6);
  for (int j = 0; j < kJointCount; ++j) {
    EXPECT_LT((back.local_rotations[j] - pose.local_rotations[j]).norm(), 1e-6) << j;
    EXPECT_NEAR(back.local_quaternions[j].norm(), 1.0, 1e-12);
    EXPECT_GE(back.local_quaternions[j].w(), 0.0);
    EXPECT_LT((back.positions[j] - posed[j]).norm(), 1e-5) << j;
    EXPECT_EQ(back.fk_positions[j], back.positions[j]) << j;
  }
}

TEST_F(ConvertRecordingTest, BvhHoldsTheChosenStreamsFramesInOrder) {
  std::vector<std::pair<std::string_view, std::string>> messages = {
      {"generation/status", "heartbeat bytes"}};
  constexpr int kFrames = 12;
  for (int i = 0; i < kFrames; ++i) {
    // Frames 4 and 5 swapped in the recording; another stream interleaved.
    const int index = i == 4 ? 5 : i == 5 ? 4 : i;
    messages.push_back({msgs::kSmplFrameTopic, msgs::Encode(SmplAt("walk", index))});
    messages.push_back({msgs::kSmplFrameTopic, msgs::Encode(SmplAt("other", i))});
  }
  const std::string bag = Record("two.kbag", messages);
  std::string output;
  EXPECT_EQ(Convert({"bvh", bag, dir_ + "/x.bvh"}, &output), 1);
  EXPECT_NE(output.find("kinema_convert: error: " + bag +
                        ": 2 streams on motion/smpl (\"walk\", \"other\"); choose one with "
                        "--stream"),
            std::string::npos)
      << output;

  ASSERT_EQ(Convert({"bvh", bag, dir_ + "/walk.bvh", "--stream", "walk"}, &output), 0) << output;
  const BvhMotion bvh = ReadBvh(dir_ + "/walk.bvh");
  ASSERT_EQ(bvh.frame_count(), kFrames);
  EXPECT_NEAR(bvh.frame_time, 1.0 / 30.0, 1e-6);
  const int pelvis = *bvh.FindJoint("Pelvis");
  for (int i = 0; i < kFrames; ++i) {
    const Eigen::Vector3d expected = PoseAt(i).root_position;
    EXPECT_LT((bvh.Translation(i, pelvis) - expected).norm(), 1e-5) << "frame " << i;
  }
  const int hip = *bvh.FindJoint("Left_hip");
  EXPECT_LT((bvh.LocalRotation(4, hip) - PoseAt(4).local_rotations[1]).norm(), 1e-4)
      << "frame 4 is the pose of frame index 4, though recorded after 5";
}

TEST_F(ConvertRecordingTest, CsvIsWhatTheRetargetBatchWriterWrites) {
  const retarget::RobotModel robot = retarget::RobotModel::Load(
      std::string(KINEMA_SOURCE_DIR) + "/assets/robots/kinema_humanoid/kinema_humanoid.xml");
  const size_t n = robot.joints().size();
  std::vector<msgs::RobotFrame> frames;
  for (int i = 0; i < 9; ++i) {
    msgs::RobotFrame f;
    f.stream = "demo";
    f.seq = f.frame = static_cast<uint64_t>(i);
    f.model_hash = robot.hash();
    f.root_position = {0.01f * static_cast<float>(i), 0.0f, 0.8f};
    const float half = 0.05f * static_cast<float>(i);
    f.root_orientation = {std::cos(half), 0.0f, 0.0f, std::sin(half)};
    for (size_t j = 0; j < n; ++j) f.joint_positions.push_back(0.001f * static_cast<float>(i * j));
    f.joint_velocities.assign(n, 0.0f);
    frames.push_back(f);
  }
  msgs::RobotDescription description = robot.Describe();
  std::vector<std::pair<std::string_view, std::string>> messages = {
      {msgs::kRobotDescriptionTopic, msgs::Encode(description)}};
  for (const msgs::RobotFrame& f : frames) {
    messages.push_back(
        {msgs::kSmplFrameTopic, msgs::Encode(SmplAt("demo", static_cast<int>(f.frame)))});
    messages.push_back({msgs::kRobotFrameTopic, msgs::Encode(f)});
    if (f.frame == 3) messages.push_back({msgs::kRobotDescriptionTopic, msgs::Encode(description)});
  }
  const std::string bag = Record("robot.kbag", messages);
  std::string output;
  ASSERT_EQ(Convert({"csv", bag, dir_ + "/robot.csv"}, &output), 0) << output;
  EXPECT_NE(output.find("9 frames of stream \"demo\" at 30 fps, robot " + robot.name()),
            std::string::npos)
      << output;
  retarget::WriteRobotCsv(dir_ + "/expected.csv", robot, frames, 30.0);
  const std::string csv = ReadText(dir_ + "/robot.csv");
  EXPECT_EQ(csv, ReadText(dir_ + "/expected.csv"));
  EXPECT_NE(csv.find("time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz," +
                     robot.joints()[0].name),
            std::string::npos);
}

TEST_F(ConvertRecordingTest, RecordingsWithoutTheTopicsFailClearly) {
  msgs::RobotFrame frame;
  frame.stream = "demo";
  frame.model_hash = "abc";
  frame.joint_positions = {0.0f};
  frame.joint_velocities = {0.0f};
  const std::string bag =
      Record("robot_only.kbag", {{msgs::kRobotFrameTopic, msgs::Encode(frame)}});
  std::string output;
  EXPECT_EQ(Convert({"bvh", bag, dir_ + "/x.bvh"}, &output), 1);
  EXPECT_NE(output.find("no motion/smpl messages in the recording"), std::string::npos) << output;
  EXPECT_EQ(Convert({"csv", bag, dir_ + "/x.csv"}, &output), 1);
  EXPECT_NE(output.find("no robot/description for the frames of stream \"demo\""),
            std::string::npos)
      << output;
  const std::string empty = Record("empty.kbag", {});
  EXPECT_EQ(Convert({"csv", empty, dir_ + "/x.csv"}, &output), 1);
  EXPECT_NE(output.find("no robot/frame messages in the recording"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/x.csv"));
  // Options that only fit the other input, and a missing input: bad command lines.
  EXPECT_EQ(Convert({"bvh", empty, dir_ + "/x.bvh", "--fps-in", "60"}, &output), 1);
  EXPECT_NE(output.find("apply to .npy input only"), std::string::npos) << output;
  EXPECT_EQ(Convert({"csv", dir_ + "/missing.kbag", dir_ + "/x.csv"}, &output), 2);
}

}  // namespace
}  // namespace kinema::model
