// The data set's draws with the newer options at their defaults: the same seed gives the same
// clips and captions as the code the shipped model was trained on. The checksums below were
// recorded from that code; a change of any pose, contact label, caption, segment record or
// stream line of these clips changes them.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "model/dataset/captions.h"
#include "model/dataset/dataset_writer.h"

namespace kinema::model {
namespace {

// FNV-1a over bytes.
struct Checksum {
  uint64_t value = 1469598103934665603ull;
  void Add(const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) {
      value ^= bytes[i];
      value *= 1099511628211ull;
    }
  }
  void Add(const std::string& text) {
    Add(text.data(), text.size());
    Add("\n", 1);
  }
  void Add(double x) { Add(&x, sizeof x); }
};

// Everything clip `index` of `config` holds: poses, contacts, segments, captions.
void AddClip(const DatasetConfig& config, int64_t index, Checksum* sum) {
  const DatasetClip clip = GenerateDatasetClip(config, index);
  for (const SmplPose& pose : clip.clip.poses) {
    for (int j = 0; j < kJointCount; ++j) {
      for (int c = 0; c < 3; ++c) sum->Add(pose.positions[j][c]);
      const Eigen::Quaterniond& q = pose.local_quaternions[j];
      for (double x : {q.w(), q.x(), q.y(), q.z()}) sum->Add(x);
    }
  }
  for (const FrameContacts& contacts : clip.clip.contacts) sum->Add(contacts.data(), 2);
  for (const SynthesizedSegment& segment : clip.clip.segments) {
    sum->Add(segment.family);
    sum->Add(static_cast<double>(segment.begin_frame));
    sum->Add(static_cast<double>(segment.end_frame));
  }
  sum->Add(static_cast<double>(clip.clip.switch_frame));
  for (const std::string& line : clip.text_lines) sum->Add(line);
  for (const std::string& line : clip.heldout) sum->Add(line);
  sum->Add(clip.segments_json);
  for (const std::string& line : clip.stream_lines) sum->Add(line);
}

uint64_t ChecksumOf(const DatasetConfig& config, int clips) {
  Checksum sum;
  for (int64_t i = 0; i < clips; ++i) AddClip(config, i, &sum);
  return sum.value;
}

DatasetConfig Defaults() {
  DatasetConfig config;
  config.seed = 1;
  config.test_fraction = 0.3;  // held-out captions of many clips too
  return config;
}

TEST(DefaultDrawsTest, TheDefaultConfigGivesTheRecordedClipsAndCaptions) {
  const uint64_t sum = ChecksumOf(Defaults(), 200);
  std::printf("default config: %016llx\n", static_cast<unsigned long long>(sum));
  EXPECT_EQ(sum, 0xfe3e1677ec47a2f5ull);
}

TEST(DefaultDrawsTest, PairsAndFollowUpsGiveTheRecordedClipsAndCaptions) {
  DatasetConfig config = Defaults();
  config.seed = 5;
  config.clips.two_segment_fraction = 1.0;
  config.clips.follow_locomotion_share = 0.5;
  config.clips.follow_moving_share = 0.5;
  config.clips.family_weights = {{"walk_forward", 2.0}, {"turn_in_place", 2.0}};
  const uint64_t sum = ChecksumOf(config, 200);
  std::printf("pairs and follow-ups: %016llx\n", static_cast<unsigned long long>(sum));
  EXPECT_EQ(sum, 0xb3a5b91a4be9cb88ull);
}

TEST(DefaultDrawsTest, TheParameterCaptionFunctionsGiveTheRecordedCaptions) {
  // The functions other parts (the evaluation's prompts) call with parameters alone.
  Checksum sum;
  std::vector<MotionParams> params;
  for (const MotionFamily& family : MotionFamilies()) {
    for (int i = 0; i < 8; ++i) {
      Rng rng = Rng::ForStream(21, static_cast<uint64_t>(i));
      params.push_back(family.sample(rng, {2.0, 10.0, false, true}));
    }
  }
  Rng rng(4);
  for (size_t i = 0; i < params.size(); ++i) {
    for (CaptionPool pool : {CaptionPool::kTraining, CaptionPool::kHeldOut}) {
      sum.Add(CaptionSegment(params[i], rng, pool));
      sum.Add(DescribeSegment(params[i], rng, pool));
      sum.Add(CaptionSequence(params[i], params[(i * 5 + 1) % params.size()], rng, pool));
      for (const std::string& c : DistinctCaptions(params[i], rng, pool, 3)) sum.Add(c);
    }
  }
  std::printf("parameter captions: %016llx\n", static_cast<unsigned long long>(sum.value));
  EXPECT_EQ(sum.value, 0x7142854c38e36f97ull);
}

}  // namespace
}  // namespace kinema::model
