// Reading one stream's frames out of a recording (msgs/recorded_streams.h), on recordings the
// tests write with real encoded messages: stream choice, frame order, the robot description
// that fits, and the errors for recordings that do not have what is asked for.
#include "msgs/recorded_streams.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <functional>

#include "msgs/recording.h"
#include "msgs/topics.h"

namespace kinema::msgs {
namespace {

class RecordingStreamsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = "/tmp/kinema-recorded-streams-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".kbag";
  }
  void TearDown() override {
    std::remove(path_.c_str());
    std::remove((path_ + ".idx").c_str());
  }
  void Write(const std::vector<std::pair<std::string_view, std::string>>& messages) {
    RecordingWriter writer(path_);
    int64_t t = 0;
    for (const auto& [topic, body] : messages) writer.Write({std::string(topic), body, t, t++});
  }
  static SmplFrame Smpl(const std::string& stream, uint64_t frame, float fps = 30.0f) {
    SmplFrame f;
    f.stream = stream;
    f.seq = frame;
    f.frame = frame;
    f.fps = fps;
    for (int j = 0; j < kSmplJointCount; ++j) f.local_rotations[4 * j] = 1.0f;
    f.root_translation = {0.1f * static_cast<float>(frame), 0.9f, 0.0f};
    return f;
  }
  static RobotDescription Description(const std::string& hash, size_t joints) {
    RobotDescription d;
    d.robot = "bot_" + hash;
    d.model_hash = hash;
    d.root_body = "pelvis";
    for (size_t i = 0; i < joints; ++i) {
      d.joint_names.push_back("j" + std::to_string(i));
      d.lower_limits.push_back(-1);
      d.upper_limits.push_back(1);
    }
    return d;
  }
  static RobotFrame Robot(const std::string& stream, uint64_t frame, const std::string& hash,
                          size_t joints) {
    RobotFrame f;
    f.stream = stream;
    f.frame = frame;
    f.seq = frame;
    f.model_hash = hash;
    f.joint_positions.assign(joints, 0.01f * static_cast<float>(frame));
    f.joint_velocities.assign(joints, 0.0f);
    return f;
  }
  static std::string Error(const std::function<void()>& read) {
    try {
      read();
    } catch (const RecordedStreamError& e) {
      return e.what();
    }
    return "(no error)";
  }

  std::string path_;
};

TEST_F(RecordingStreamsTest, TheOnlyStreamInFrameOrderWithoutRepeats) {
  Write({{"generation/status", "not a frame"},
         {kSmplFrameTopic, Encode(Smpl("walk", 1, 20.0f))},
         {kSmplFrameTopic, Encode(Smpl("walk", 0, 20.0f))},
         {kSmplFrameTopic, "\x81"},  // undecodable: skipped and counted
         {kSmplFrameTopic, Encode(Smpl("walk", 2, 20.0f))},
         {kSmplFrameTopic, Encode(Smpl("walk", 1, 20.0f))}});
  const RecordedSmplStream s = ReadSmplStream(path_, "");
  EXPECT_EQ(s.stream, "walk");
  ASSERT_EQ(s.frames.size(), 3u);
  for (uint64_t i = 0; i < 3; ++i) EXPECT_EQ(s.frames[i].frame, i);
  EXPECT_FLOAT_EQ(s.frames[2].root_translation[0], 0.2f);
  EXPECT_EQ(s.fps, 20.0);
  EXPECT_EQ(s.undecodable, 1u);
  EXPECT_EQ(s.duplicates, 1u);
}

TEST_F(RecordingStreamsTest, SeveralStreamsNeedAChoiceAndTheErrorListsThem) {
  Write({{kSmplFrameTopic, Encode(Smpl("a", 0))},
         {kSmplFrameTopic, Encode(Smpl("b", 0))},
         {kSmplFrameTopic, Encode(Smpl("b", 1))}});
  EXPECT_NE(Error([&] {
              ReadSmplStream(path_, "");
            }).find("2 streams on motion/smpl (\"a\", \"b\"); choose one with --stream"),
            std::string::npos);
  EXPECT_EQ(ReadSmplStream(path_, "b").frames.size(), 2u);
  const std::string unknown = Error([&] { ReadSmplStream(path_, "c"); });
  EXPECT_NE(unknown.find(path_ + ": no stream \"c\" on motion/smpl; the recording holds \"a\", "
                                 "\"b\""),
            std::string::npos)
      << unknown;
}

TEST_F(RecordingStreamsTest, ARecordingWithoutTheTopicSaysSo) {
  Write({{"sim/status", "x"}, {kRobotFrameTopic, Encode(Robot("s", 0, "h1", 2))}});
  const std::string error = Error([&] { ReadSmplStream(path_, ""); });
  EXPECT_NE(error.find(path_ + ": no motion/smpl messages in the recording"), std::string::npos)
      << error;
  Write({{kSmplFrameTopic, Encode(Smpl("s", 0))}});
  EXPECT_NE(Error([&] { ReadRobotStream(path_, ""); }).find("no robot/frame messages"),
            std::string::npos);
}

TEST_F(RecordingStreamsTest, RobotFramesComeWithTheDescriptionOfTheirModel) {
  Write({{kRobotDescriptionTopic, Encode(Description("old", 3))},
         {kSmplFrameTopic, Encode(Smpl("s", 0, 25.0f))},
         {kRobotFrameTopic, Encode(Robot("s", 0, "h1", 2))},
         {kRobotDescriptionTopic, Encode(Description("h1", 2))},
         {kRobotFrameTopic, Encode(Robot("s", 1, "h1", 2))}});
  const RecordedRobotStream r = ReadRobotStream(path_, "");
  EXPECT_EQ(r.stream, "s");
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[1].frame, 1u);
  EXPECT_EQ(r.description.robot, "bot_h1");
  EXPECT_EQ(r.description.joint_names, (std::vector<std::string>{"j0", "j1"}));
  EXPECT_EQ(r.fps, 25.0) << "the stream's SmplFrame rate";
}

TEST_F(RecordingStreamsTest, RobotFramesWithoutAFittingDescriptionAreAnError) {
  Write({{kRobotFrameTopic, Encode(Robot("s", 0, "h1", 2))}});
  const std::string none = Error([&] { ReadRobotStream(path_, ""); });
  EXPECT_NE(none.find("no robot/description for the frames of stream \"s\" (model h1); the "
                      "recording has none"),
            std::string::npos)
      << none;
  Write({{kRobotDescriptionTopic, Encode(Description("h2", 2))},
         {kRobotFrameTopic, Encode(Robot("s", 0, "h1", 2))}});
  const std::string other = Error([&] { ReadRobotStream(path_, ""); });
  EXPECT_NE(other.find("the recording's are for bot_h2 (model h2)"), std::string::npos) << other;
  Write({{kRobotDescriptionTopic, Encode(Description("h1", 3))},
         {kRobotFrameTopic, Encode(Robot("s", 0, "h1", 2))}});
  const std::string count = Error([&] { ReadRobotStream(path_, ""); });
  EXPECT_NE(count.find("has 2 joint values for model h1; robot bot_h1 (model h1) has 3 joints"),
            std::string::npos)
      << count;
}

// Flips one byte of the file at `offset`.
void FlipByte(const std::string& path, long offset) {
  FILE* f = std::fopen(path.c_str(), "r+b");
  ASSERT_NE(f, nullptr);
  std::fseek(f, offset, SEEK_SET);
  const int byte = std::fgetc(f);
  std::fseek(f, offset, SEEK_SET);
  std::fputc(byte ^ 0x01, f);
  std::fclose(f);
}

TEST_F(RecordingStreamsTest, DamageLosesTheFramesItTouchesAndIsReported) {
  Write({{kSmplFrameTopic, Encode(Smpl("s", 0))},
         {kSmplFrameTopic, Encode(Smpl("s", 1))},
         {kSmplFrameTopic, Encode(Smpl("s", 2))}});
  const RecordedSmplStream intact = ReadSmplStream(path_, "");
  EXPECT_FALSE(intact.damage.any());
  const long second =
      static_cast<long>(12 + 32 + kSmplFrameTopic.size() + Encode(Smpl("s", 0)).size());
  FlipByte(path_, second + 50);
  const RecordedSmplStream s = ReadSmplStream(path_, "");
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[0].frame, 0u);
  EXPECT_EQ(s.frames[1].frame, 2u);
  EXPECT_EQ(s.damage.regions, 1u);
  EXPECT_EQ(s.damage.first_offset, static_cast<uint64_t>(second));
  EXPECT_EQ(s.damage.skipped_bytes, 32 + kSmplFrameTopic.size() + Encode(Smpl("s", 1)).size());

  // When the damage took every frame, the error says the file is damaged.
  Write({{kSmplFrameTopic, Encode(Smpl("s", 0))}});
  FlipByte(path_, 12 + 40);
  const std::string error = Error([&] { ReadSmplStream(path_, ""); });
  EXPECT_NE(error.find("no motion/smpl messages in the recording (it is damaged: "),
            std::string::npos)
      << error;
}

TEST_F(RecordingStreamsTest, NotARecordingIsARecordingError) {
  FILE* f = std::fopen(path_.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("time,root_x\n", f);
  std::fclose(f);
  EXPECT_THROW(ReadSmplStream(path_, ""), RecordingError);
}

}  // namespace
}  // namespace kinema::msgs
