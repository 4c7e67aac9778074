#include "sim/motion_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

#include "msgs/recording.h"
#include "msgs/topics.h"
#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

std::string TempPath(const std::string& name) {
  return "/tmp/kinema_motion_file_test_" + std::to_string(getpid()) + "_" + name;
}

class MotionFileTest : public ::testing::Test {
 protected:
  MotionFileTest() : robot_(testing::LoadG1({"physics.free=false", "physics.assisted=false"})) {}
  ~MotionFileTest() override {
    for (const std::string& p : paths_) {
      std::remove(p.c_str());
      std::remove((p + ".idx").c_str());
    }
  }
  std::string Path(const std::string& name) {
    paths_.push_back(TempPath(name));
    return paths_.back();
  }
  std::string WriteText(const std::string& name, const std::string& text) {
    const std::string path = Path(name);
    std::ofstream(path) << text;
    return path;
  }
  std::string Header() {
    std::string h = "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz";
    for (const SimJoint& j : robot_.joints()) h += "," + j.name;
    return h + "\n";
  }
  std::string Row(double t, double q0 = 0.0) {
    std::string r = std::to_string(t) + ",0,0,0.793,1,0,0,0";
    for (size_t i = 0; i < robot_.joints().size(); ++i)
      r += i == 0 ? "," + std::to_string(q0) : ",0";
    return r + "\n";
  }
  SimRobot robot_;
  std::vector<std::string> paths_;
};

TEST_F(MotionFileTest, CsvRoundTripGivesTheSameResult) {
  const std::vector<MotionFrame> frames = testing::SquatWaveMotion(robot_);
  const std::string path = Path("squat.csv");
  WriteMotionCsv(path, testing::JointNames(robot_), frames);
  EXPECT_EQ(DetectMotionFormat(path), MotionFormat::kCsv);
  Validation from_file(robot_, "squat", Validation::Mode::kImmediate);
  const FeedSummary fed = FeedCsv(path, robot_, &from_file);
  EXPECT_EQ(fed.records, frames.size());
  const ValidationResult a = from_file.Result();
  const ValidationResult b = testing::ValidateFrames(robot_, frames, Validation::Mode::kImmediate);
  EXPECT_EQ(a.input.accepted, frames.size());
  EXPECT_EQ(a.kinematic.max_joint_speed_radps, b.kinematic.max_joint_speed_radps);
  EXPECT_EQ(a.kinematic.max_penetration_m, b.kinematic.max_penetration_m);
}

TEST_F(MotionFileTest, CsvJointColumnsMayComeInAnyOrder) {
  std::string h = "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz";
  for (auto it = robot_.joints().rbegin(); it != robot_.joints().rend(); ++it) h += "," + it->name;
  std::string rows;
  for (int i = 0; i < 3; ++i) {
    rows += std::to_string(i / 30.0) + ",0,0,0.793,1,0,0,0";
    for (size_t j = 0; j < robot_.joints().size(); ++j) {
      rows += j + 1 == robot_.joints().size() ? ",0.3" : ",0";  // last column: the first joint
    }
    rows += "\n";
  }
  Validation v(robot_, "x", Validation::Mode::kImmediate);
  FeedCsv(WriteText("reversed.csv", h + "\n" + rows), robot_, &v);
  const ValidationResult r = v.Result();
  EXPECT_EQ(r.input.accepted, 3u);
  EXPECT_EQ(r.kinematic.tightest_joint.empty(), false);
}

TEST_F(MotionFileTest, CsvHeadersForAnotherRobotAreClearErrors) {
  Validation v(robot_, "x", Validation::Mode::kImmediate);
  try {
    FeedCsv(WriteText("other.csv",
                      "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz,"
                      "elbow\n0,0,0,1,1,0,0,0,0\n"),
            robot_, &v);
    FAIL();
  } catch (const MotionFileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("not its joints: elbow"), std::string::npos) << what;
    EXPECT_NE(what.find("left_knee_joint"), std::string::npos) << what;
  }
  EXPECT_THROW(FeedCsv(WriteText("bad.csv", "t,x\n1,2\n"), robot_, &v), MotionFileError);
  EXPECT_THROW(FeedCsv(WriteText("empty.csv", "# only a comment\n"), robot_, &v), MotionFileError);
  EXPECT_THROW(FeedCsv("/nonexistent.csv", robot_, &v), MotionFileError);
}

TEST_F(MotionFileTest, BadCsvRowsAreCountedNotFatal) {
  const std::string text = Header() + Row(0.0) + "# a comment\n\n" + Row(1 / 30.0) +
                           "0.1,1,2\n" +                    // too few fields
                           Row(0.2).replace(0, 3, "abc") +  // unparsable
                           Row(0.3, NAN) +                  // NaN
                           Row(0.02) +                      // time going back
                           Row(0.4);
  Validation v(robot_, "x", Validation::Mode::kImmediate);
  FeedCsv(WriteText("rows.csv", text), robot_, &v);
  const InputCounters& in = v.Result().input;
  EXPECT_EQ(in.accepted, 3u);
  EXPECT_EQ(in.decode_errors, 2u);
  EXPECT_EQ(in.non_finite, 1u);
  EXPECT_EQ(in.out_of_order, 1u);
}

TEST_F(MotionFileTest, RecordingsGiveTheirStreamAndCountTheRest) {
  const std::string path = Path("run.kbag");
  const std::vector<MotionFrame> frames = testing::StandMotion(robot_, 0.5);
  {
    msgs::RecordingWriter writer(path);
    msgs::RobotDescription d = robot_.robot().Describe();
    writer.Write({std::string(msgs::kRobotDescriptionTopic), msgs::Encode(d), 1, 1});
    d.model_hash = "0123456789abcdef";
    d.robot = "other_robot";
    writer.Write({std::string(msgs::kRobotDescriptionTopic), msgs::Encode(d), 1, 1});
    for (size_t i = 0; i < frames.size(); ++i) {
      msgs::RobotFrame f = testing::ToRobotFrame(robot_, frames[i], i, "walk");
      if (i == 5) f.model_hash = "0123456789abcdef";
      writer.Write({std::string(msgs::kRobotFrameTopic), msgs::Encode(f), 2, 2});
      writer.Write({std::string(msgs::kRobotFrameTopic),
                    msgs::Encode(testing::ToRobotFrame(robot_, frames[i], i, "other")), 2, 2});
    }
    writer.Write({std::string(msgs::kRobotFrameTopic), "\x81\xa4type\xa3odd", 3, 3});  // garbage
    writer.Write({"sim/report", "x", 4, 4});  // another topic: ignored
  }
  EXPECT_EQ(DetectMotionFormat(path), MotionFormat::kRecording);
  EXPECT_EQ(RecordingStreams(path), (std::vector<std::string>{"walk", "other"}));
  Validation v(robot_, "walk", Validation::Mode::kDeferred);
  const FeedSummary fed = FeedRecording(path, "walk", robot_, &v);
  v.Run(1);
  const ValidationResult r = v.Result();
  EXPECT_EQ(r.input.accepted, frames.size() - 1);
  EXPECT_EQ(r.input.hash_mismatch, 1u);
  EXPECT_EQ(r.input.decode_errors, 1u);
  EXPECT_EQ(fed.other_streams, (std::vector<std::string>{"other"}));
  EXPECT_EQ(fed.descriptions, 2u);
  ASSERT_EQ(fed.warnings.size(), 1u);
  EXPECT_NE(fed.warnings[0].find("other_robot"), std::string::npos);
  EXPECT_THROW(RecordingStreams(WriteText("fake.kbag", "KINEMABAG\n\x09\x00")), MotionFileError);
}

TEST_F(MotionFileTest, ADamagedRecordingIsValidatedPastTheDamageWithAWarning) {
  const std::string path = Path("damaged.kbag");
  const std::vector<MotionFrame> frames = testing::StandMotion(robot_, 0.5);
  std::vector<uint64_t> offsets;
  {
    msgs::RecordingWriter writer(path);
    writer.Write(
        {std::string(msgs::kRobotDescriptionTopic), msgs::Encode(robot_.robot().Describe()), 1, 1});
    for (size_t i = 0; i < frames.size(); ++i) {
      offsets.push_back(writer.bytes());
      writer.Write({std::string(msgs::kRobotFrameTopic),
                    msgs::Encode(testing::ToRobotFrame(robot_, frames[i], i, "walk")), 2, 2});
    }
    offsets.push_back(writer.bytes());
  }
  {  // One flipped byte in the body of frame 3, and the last frame cut short.
    std::string bytes;
    {
      std::ifstream in(path, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    bytes[offsets[3] + 60] ^= 0x01;
    bytes.resize(offsets[frames.size() - 1] + 10);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  }
  Validation v(robot_, "walk", Validation::Mode::kDeferred);
  const FeedSummary fed = FeedRecording(path, "walk", robot_, &v);
  v.Run(1);
  EXPECT_EQ(v.Result().input.accepted, frames.size() - 2);
  ASSERT_EQ(fed.warnings.size(), 1u);
  const uint64_t skipped = (offsets[4] - offsets[3]) + 10;
  EXPECT_EQ(fed.warnings[0], path + " is damaged: " + std::to_string(skipped) +
                                 " bytes skipped in 2 damaged regions, the first at offset " +
                                 std::to_string(offsets[3]) +
                                 "; its intact records were validated");
}

}  // namespace
}  // namespace kinema::sim
