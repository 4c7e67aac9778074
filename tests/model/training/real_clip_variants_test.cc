// The real clip's training variants (model/training/training_data.h, RealClipVariants) on the real
// clip: what each speed keeps of the motion, what a posed copy changes and keeps, and bad settings.
#include "model/training/real_clip_variants.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "model/motion/features.h"
#include "model/motion/motion_codec.h"
#include "model/training/training_data.h"

namespace kinema::model {
namespace {

const std::string kClip = std::string(KINEMA_SHARED_DIR) + "/data/clip_000000_272.npy";

std::vector<SmplPose> Poses(const FloatArray& a) {
  FeatureMatrix f(a.dim(0), a.dim(1));
  for (int64_t i = 0; i < f.size(); ++i) f.data()[i] = a.values[i];
  return DecodeSequence(f);
}

TEST(RealClipVariantsTest, WithoutAugmentationItIsTheClipsTrainingPartAt30Fps) {
  const FloatArray whole = ReadClipAt30Fps(kClip, 60.0);
  const std::vector<FloatArray> parts = RealClipVariants(kClip, 60.0, 0.6, {});
  ASSERT_EQ(parts.size(), 1u);
  const int64_t frames = static_cast<int64_t>(std::floor(whole.dim(0) * 0.6));
  ASSERT_EQ(parts[0].dim(0), frames);
  EXPECT_TRUE(std::equal(parts[0].values.begin(), parts[0].values.end(), whole.values.begin()));
}

TEST(RealClipVariantsTest, EachSpeedCoversTheSameStretchOfTheMotionAndNoHeldOutFrame) {
  RealClipAugmentation a;
  a.speeds = {0.8, 1.0, 1.25};
  const std::vector<FloatArray> parts = RealClipVariants(kClip, 60.0, 0.6, a);
  ASSERT_EQ(parts.size(), 3u);
  const int64_t at_speed_1 = parts[1].dim(0);
  // Slower playback: more frames for the same stretch; faster: fewer (one less at the cut).
  EXPECT_NEAR(parts[0].dim(0), at_speed_1 / 0.8, 2.0);
  EXPECT_NEAR(parts[2].dim(0), at_speed_1 / 1.25, 2.0);
  // The same stretch of ground: the pelvis path ends within a few cm of the same place.
  const Eigen::Vector3d end_1 = Poses(parts[1]).back().root_position;
  for (int k : {0, 2}) {
    const Eigen::Vector3d end = Poses(parts[k]).back().root_position;
    EXPECT_LT((end - end_1).head<1>().norm() + std::abs(end.z() - end_1.z()), 0.1) << "speed " << k;
  }
  // The pelvis moves 1.25 times as fast in the faster variant.
  const auto speed = [](const std::vector<SmplPose>& p) {
    double path = 0.0;
    for (size_t f = 1; f < p.size(); ++f)
      path += (p[f].root_position - p[f - 1].root_position).norm();
    return path * 30.0 / static_cast<double>(p.size() - 1);
  };
  EXPECT_NEAR(speed(Poses(parts[2])) / speed(Poses(parts[1])), 1.25, 0.1);
}

TEST(RealClipVariantsTest, APosedCopyKeepsThePelvisPathAndChangesTheLimbs) {
  RealClipAugmentation a;
  a.posed_copies = 2;
  a.joint_jitter_deg = 10.0;
  a.bone_jitter = 0.05;
  const std::vector<FloatArray> parts = RealClipVariants(kClip, 60.0, 0.6, a);
  ASSERT_EQ(parts.size(), 3u);
  const std::vector<SmplPose> original = Poses(parts[0]);
  for (int c : {1, 2}) {
    const std::vector<SmplPose> copy = Poses(parts[c]);
    ASSERT_EQ(copy.size(), original.size());
    // The pelvis keeps its steps, and its height up to one offset for the whole copy (the legs'
    // new lengths). Its path as a whole may turn about the start: the features' heading follows
    // the hips, and the jittered hips face a little elsewhere.
    const double offset = copy[0].root_position.y() - original[0].root_position.y();
    EXPECT_LT(std::abs(offset), 0.1);
    double pelvis = 0.0, wrist = 0.0;
    for (size_t f = 0; f < copy.size(); ++f) {
      pelvis = std::max(
          pelvis, std::abs(copy[f].root_position.y() - original[f].root_position.y() - offset));
      if (f > 0) {
        const auto step = [f](const std::vector<SmplPose>& p) {
          const Eigen::Vector3d d = p[f].root_position - p[f - 1].root_position;
          return std::hypot(d.x(), d.z());
        };
        pelvis = std::max(pelvis, std::abs(step(copy) - step(original)));
      }
      wrist += ((copy[f].positions[21] - copy[f].positions[0]) -
                (original[f].positions[21] - original[f].positions[0]))
                   .norm() /
               static_cast<double>(copy.size());
    }
    EXPECT_LT(pelvis, 0.01) << "copy " << c;
    EXPECT_GT(wrist, 0.01) << "copy " << c;  // the arm chain turned by up to 10 deg per joint
    EXPECT_LT(wrist, 0.3) << "copy " << c;
  }
  EXPECT_NE(parts[1].values, parts[2].values);  // each copy draws its own body
  // Seeded: the same seed gives the same copies.
  EXPECT_EQ(RealClipVariants(kClip, 60.0, 0.6, a)[1].values, parts[1].values);
}

TEST(RealClipVariantsTest, BadSettingsAreClearErrors) {
  const auto expect_error = [](RealClipAugmentation a, const std::string& needle) {
    try {
      RealClipVariants(kClip, 60.0, 0.6, a);
      ADD_FAILURE() << "accepted a bad augmentation; expected '" << needle << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  RealClipAugmentation a;
  a.speeds = {};
  expect_error(a, "no playback speed");
  a.speeds = {1.0, 0.0};
  expect_error(a, "playback speeds");
  a.speeds = {std::nan("")};
  expect_error(a, "playback speeds");
  a = {};
  a.posed_copies = -1;
  expect_error(a, "posed copies");
  a = {};
  a.joint_jitter_deg = 90;
  expect_error(a, "joint jitter");
  a = {};
  a.bone_jitter = -0.1;
  expect_error(a, "bone jitter");
}

}  // namespace
}  // namespace kinema::model
