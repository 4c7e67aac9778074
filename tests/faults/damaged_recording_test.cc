// A recording damaged in the middle: one flipped byte must lose one record, not the rest of the
// file, and `kinema_bag info` must say so (exit 1, the bytes skipped and where) unless --force.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "msgs/recording.h"
#include "msgs/smpl_frame.h"
#include "msgs/topics.h"
#include "tests/support/child_process.h"

namespace kinema::msgs {
namespace {

using kinema::testing::ChildProcess;
using std::chrono::seconds;

constexpr uint64_t kFrames = 450;

// A frame of a body turning on the spot: unit quaternions about z, moving joint positions.
SmplFrame TurningFrame(uint64_t index) {
  SmplFrame f;
  f.stream = "damaged";
  f.seq = index;
  f.frame = index;
  f.t_mono_ns = static_cast<int64_t>(index) * 33'333'333;
  f.t_wall_ns = 1'700'000'000'000'000'000 + f.t_mono_ns;
  f.end_of_stream = index + 1 == kFrames;
  for (int j = 0; j < kSmplJointCount; ++j) {
    const double angle = 0.01 * static_cast<double>(index) * (1 + j % 3);
    f.local_rotations[4 * j] = static_cast<float>(std::cos(angle / 2));
    f.local_rotations[4 * j + 3] = static_cast<float>(std::sin(angle / 2));
    f.joint_positions[3 * j] = static_cast<float>(0.1 * std::cos(angle) * j);
    f.joint_positions[3 * j + 1] = static_cast<float>(0.1 * std::sin(angle) * j);
    f.joint_positions[3 * j + 2] = static_cast<float>(0.05 * j);
  }
  f.root_orientation = {f.local_rotations[0], 0.0f, 0.0f, f.local_rotations[3]};
  f.root_translation = {0.0f, 0.0f, 0.9f};
  return f;
}

TEST(DamagedRecordingTest, AFlippedByteInTheMiddleLosesExactlyOneRecord) {
  const std::string bag =
      "/tmp/kinema-damaged-recording-test-" + std::to_string(::getpid()) + ".kbag";
  std::vector<std::string> bodies;
  std::vector<uint64_t> offsets;  // of each record, then the file size
  {
    RecordingWriter writer(bag);
    for (uint64_t i = 0; i < kFrames; ++i) {
      bodies.push_back(Encode(TurningFrame(i)));
      offsets.push_back(writer.bytes());
      writer.Write({std::string(kSmplFrameTopic), bodies.back(),
                    1'700'000'000'000'000'000 + static_cast<int64_t>(i),
                    static_cast<int64_t>(i) * 33'333'333});
    }
    offsets.push_back(writer.bytes());
  }
  ChildProcess intact({KINEMA_BAG_BIN, "info", bag});
  ASSERT_EQ(intact.Wait(seconds(10)), 0) << intact.stderr_text();
  ASSERT_NE(intact.stdout_text().find("records:   " + std::to_string(kFrames) + "\n"),
            std::string::npos)
      << intact.stdout_text();

  // Flip one byte in the middle of the file; find the record it belongs to.
  const uint64_t middle = offsets.back() / 2;
  size_t hit = 0;
  while (offsets[hit + 1] <= middle) ++hit;
  ASSERT_GT(hit, 0u);
  ASSERT_LT(hit, kFrames - 1);
  {
    std::FILE* file = std::fopen(bag.c_str(), "r+b");
    ASSERT_NE(file, nullptr);
    ASSERT_EQ(std::fseek(file, static_cast<long>(middle), SEEK_SET), 0);
    const int byte = std::fgetc(file);
    ASSERT_EQ(std::fseek(file, static_cast<long>(middle), SEEK_SET), 0);
    ASSERT_NE(std::fputc(byte ^ 0x04, file), EOF);
    ASSERT_EQ(std::fclose(file), 0);
  }
  const uint64_t record_size = offsets[hit + 1] - offsets[hit];
  const std::string damage = std::to_string(record_size) +
                             " bytes skipped in 1 damaged region at offset " +
                             std::to_string(offsets[hit]);

  ChildProcess info({KINEMA_BAG_BIN, "info", bag});
  EXPECT_EQ(info.Wait(seconds(10)), 1) << info.stdout_text() << info.stderr_text();
  EXPECT_NE(info.stderr_text().find(bag + " is damaged: " + damage), std::string::npos)
      << info.stderr_text();

  ChildProcess forced({KINEMA_BAG_BIN, "info", bag, "--force"});
  EXPECT_EQ(forced.Wait(seconds(10)), 0) << forced.stderr_text();
  EXPECT_NE(forced.stdout_text().find("records:   " + std::to_string(kFrames - 1) + "\n"),
            std::string::npos)
      << forced.stdout_text();
  EXPECT_NE(forced.stdout_text().find("motion/smpl  (smpl_frame)  " + std::to_string(kFrames - 1) +
                                      " messages"),
            std::string::npos)
      << forced.stdout_text();
  EXPECT_NE(forced.stdout_text().find("damage:    " + damage), std::string::npos)
      << forced.stdout_text();
  EXPECT_NE(forced.stderr_text().find("warning: " + bag + " is damaged: " + damage),
            std::string::npos)
      << forced.stderr_text();

  // Every record but the damaged one reads back unaltered and decodes.
  RecordingReader reader(bag);
  size_t expected = 0;
  while (std::optional<Record> record = reader.Next()) {
    if (expected == hit) ++expected;
    ASSERT_LT(expected, bodies.size());
    ASSERT_EQ(record->body, bodies[expected]) << "record " << expected;
    EXPECT_EQ(DecodeSmplFrame(record->body).frame, expected);
    ++expected;
  }
  EXPECT_EQ(expected, kFrames);
  EXPECT_EQ(reader.damage().skipped_bytes, record_size);
  ::unlink(bag.c_str());
  ::unlink((bag + ".idx").c_str());
}

}  // namespace
}  // namespace kinema::msgs
