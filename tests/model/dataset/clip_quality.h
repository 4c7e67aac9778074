// The kinematic-quality bounds every generated clip must meet, and their measure over many
// sampled clips: shared by the tests of the clip generator.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <thread>
#include <vector>

#include "model/dataset/clip.h"
#include "model/dataset/motion_quality.h"

namespace kinema::model {

// Generates `count` clips with the data set's sampler (seeded per index) on two threads and
// merges their quality measures in index order.
inline KinematicQuality MeasureMany(int count, const ClipSamplerConfig& config, uint64_t seed,
                                    std::vector<KinematicQuality>* per_clip = nullptr) {
  std::vector<KinematicQuality> results(static_cast<size_t>(count));
  const auto work = [&](int begin) {
    for (int i = begin; i < count; i += 2) {
      Rng rng = Rng::ForStream(seed, static_cast<uint64_t>(i));
      const SynthesizedClip clip = SynthesizeClip(SampleClipSpec(rng, config));
      results[static_cast<size_t>(i)] =
          MeasureKinematics(clip.poses, clip.contacts, clip.skeleton, clip.fps);
    }
  };
  std::thread other(work, 1);
  work(0);
  other.join();
  KinematicQuality total;
  for (const KinematicQuality& q : results) total.Merge(q);
  if (per_clip != nullptr) *per_clip = results;
  return total;
}

// The kinematic-quality bounds every generated clip must meet.
inline void ExpectQuality(const KinematicQuality& q, bool mostly_planted = true) {
  if (mostly_planted) {
    EXPECT_GT(q.contact_samples, q.frames / 2);
  }
  EXPECT_LE(q.mean_sliding(), 0.01) << "m/s of sliding during contact, on average";
  EXPECT_LE(q.max_sliding, 0.02) << "m/s";
  EXPECT_LE(q.max_contact_height, 0.005) << "a planted toe joint off the floor (IK failed)";
  EXPECT_GE(q.min_joint_height, -0.01) << "m, floor penetration";
  EXPECT_LE(q.max_joint_speed, 14.0) << "m/s";
  EXPECT_LE(q.max_joint_acceleration, 250.0) << "m/s^2";
  EXPECT_LE(q.max_angular_speed, 35.0) << "rad/s";
  EXPECT_EQ(q.knee_violations, 0);
  EXPECT_EQ(q.elbow_violations, 0);
  EXPECT_EQ(q.range_violations, 0);
  EXPECT_GE(q.min_pelvis_ratio, 0.4) << "pelvis height / straight-leg standing height";
  EXPECT_LE(q.max_pelvis_ratio, 1.1);
}

}  // namespace kinema::model
