// The streaming decoder's per-frame path allocates nothing. Counted with
// tests/support/counting_allocator.h, so the check holds in every build.
#include <gtest/gtest.h>

#include "model/motion/motion_codec.h"
#include "model/motion/normalizer.h"
#include "tests/model/clip_data.h"
#include "tests/support/counting_allocator.h"

namespace kinema::model {
namespace {

long Allocations() { return kinema::testing::HeapAllocations(); }

TEST(DecoderAllocTest, CountingWorks) {
  const long before = Allocations();
  std::vector<int>* v = new std::vector<int>(10);
  delete v;
  EXPECT_EQ(Allocations() - before, 2);
}

TEST(DecoderAllocTest, StreamingDecodeAllocatesNothingPerFrame) {
  FeatureMatrix clip = testing::LoadClip();
  const FeatureNormalizer normalizer = FeatureNormalizer::FromNpy(
      testing::DataPath("humanml3d_272_mean.npy"), testing::DataPath("humanml3d_272_std.npy"));
  normalizer.Normalize(clip);  // as the model would emit it
  for (const bool fk : {true, false}) {
    DecoderConfig config;
    config.forward_kinematics = fk;
    config.measure_skeleton = fk;
    StreamingDecoder decoder(config);
    std::vector<SmplPose> poses;
    FeatureMatrix chunk = clip.topRows(4);
    normalizer.Denormalize(chunk);
    decoder.DecodeChunk(chunk, &poses);  // the first chunk sizes `poses`
    const long before = Allocations();
    for (Eigen::Index start = 4; start + 4 <= clip.rows(); start += 4) {
      chunk = clip.middleRows(start, 4);  // same size: no reallocation
      normalizer.Denormalize(chunk);
      decoder.DecodeChunk(chunk, &poses);
    }
    SmplPose pose;
    for (Eigen::Index i = 0; i < 8; ++i) decoder.DecodeFrame(chunk.row(i % 4), &pose);
    EXPECT_EQ(Allocations() - before, 0) << "forward_kinematics = " << fk;
    EXPECT_GT(decoder.frames_decoded(), 1280);
  }
}

}  // namespace
}  // namespace kinema::model
