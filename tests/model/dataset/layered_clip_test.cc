// Layered clips: an arm action played on the arms of a segment that moves the legs. The legs,
// pelvis, root, spine and head are exactly the base motion's; the arms do the action; the clips
// meet the quality bounds; the sampler draws them as configured.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/dataset/clip.h"
#include "model/dataset/motion_quality.h"
#include "msgs/smpl_skeleton.h"
#include "tests/model/dataset/clip_quality.h"

namespace kinema::model {
namespace {

// Joints the base motion owns: everything but the arm chains.
const std::vector<int> kBaseJoints = {
    msgs::kPelvis,    msgs::kLeftHip,   msgs::kRightHip,  msgs::kSpine1,     msgs::kLeftKnee,
    msgs::kRightKnee, msgs::kSpine2,    msgs::kLeftAnkle, msgs::kRightAnkle, msgs::kSpine3,
    msgs::kLeftFoot,  msgs::kRightFoot, msgs::kNeck,      msgs::kHead};

// Which arms (left, right) an arm action moves: the named hand or arms; both for punches (the
// other fist keeps its guard) and claps.
std::vector<bool> ActingSides(const MotionParams& action) {
  Side side = Side::kBoth;
  if (const auto* p = std::get_if<WaveParams>(&action)) side = p->hand;
  if (const auto* p = std::get_if<RaiseArmsParams>(&action)) side = p->arms;
  if (const auto* p = std::get_if<ReachParams>(&action)) side = p->hand;
  return {side != Side::kRight, side != Side::kLeft};
}

ClipSamplerConfig LayeredOnly(const std::string& base) {
  ClipSamplerConfig config;
  config.families = {base};
  config.layered_share = 1.0;
  return config;
}

// The world rotation of the thorax (spine3) of a pose.
Eigen::Matrix3d ThoraxRotation(const SmplPose& pose) {
  return pose.local_rotations[msgs::kPelvis] * pose.local_rotations[msgs::kSpine1] *
         pose.local_rotations[msgs::kSpine2] * pose.local_rotations[msgs::kSpine3];
}

// A wrist's position in the thorax frame, m: where the arm puts the hand, whatever the trunk does.
Eigen::Vector3d WristInThorax(const SmplPose& pose, int side) {
  return ThoraxRotation(pose).transpose() *
         (pose.positions[msgs::kLeftWrist + side] - pose.positions[msgs::kSpine3]);
}

TEST(LayeredClipTest, TheBaseKeepsItsLegsAndRootAndTheArmsDoTheAction) {
  int checked = 0;
  std::set<std::string> actions;
  for (const std::string base :
       {"walk_forward", "walk_backward", "walk_curve", "jog", "turn_in_place", "spin"}) {
    for (int i = 0; i < 8; ++i) {
      SCOPED_TRACE(base + " " + std::to_string(i));
      Rng rng = Rng::ForStream(41, static_cast<uint64_t>(i));
      const ClipSpec spec = SampleClipSpec(rng, LayeredOnly(base));
      ASSERT_EQ(spec.segments.size(), 1u);
      ASSERT_TRUE(spec.segments[0].layer.has_value());
      EXPECT_EQ(spec.segments[0].family, base);
      const SegmentLayer layer = *spec.segments[0].layer;
      actions.insert(layer.family);
      ClipSpec alone = spec;  // the base motion without the layer
      alone.segments[0].layer.reset();
      ClipSpec action = spec;  // the arm action standing, same body
      action.segments[0] = {layer.family, layer.params};
      const SynthesizedClip layered = SynthesizeClip(spec);
      const SynthesizedClip plain = SynthesizeClip(alone);
      const SynthesizedClip acting = SynthesizeClip(action);
      ASSERT_EQ(layered.poses.size(), plain.poses.size());
      ASSERT_TRUE(layered.segments[0].layer.has_value()) << "the clip records its layer";
      EXPECT_EQ(layered.segments[0].layer->family, layer.family);
      EXPECT_FALSE(plain.segments[0].layer.has_value());
      EXPECT_LE(acting.poses.size(), layered.poses.size()) << "the action fits in the segment";
      // Legs, pelvis, root, spine and head: bit-identical to the base alone; contacts too.
      for (size_t f = 0; f < layered.poses.size(); ++f) {
        for (int j : kBaseJoints) {
          ASSERT_EQ(layered.poses[f].positions[j], plain.poses[f].positions[j]) << f << " " << j;
          ASSERT_EQ(layered.poses[f].local_rotations[j], plain.poses[f].local_rotations[j]);
        }
        ASSERT_EQ(layered.contacts[f], plain.contacts[f]);
      }
      // The arms: the action's, relative to the thorax, once blended in and before blending out.
      const int blend = static_cast<int>(std::lround(0.3 * layered.fps));
      const int last = static_cast<int>(acting.poses.size()) - 1;
      const int frames = static_cast<int>(layered.poses.size());
      const std::vector<bool> acts = ActingSides(layer.params);
      double moved = 0.0, largest_difference = 0.0;
      for (int f = blend; f <= std::min(last, frames - 1 - blend); ++f) {
        for (int side = 0; side < 2; ++side) {
          const Eigen::Vector3d own = WristInThorax(layered.poses[f], side);
          if (acts[side]) {
            const Eigen::Vector3d expected = WristInThorax(acting.poses[f], side);
            largest_difference = std::max(largest_difference, (own - expected).norm());
            moved = std::max(moved, (own - WristInThorax(plain.poses[f], side)).norm());
          } else {
            // The arm the action leaves alone keeps the base's swing.
            ASSERT_EQ(layered.poses[f].local_rotations[msgs::kLeftShoulder + side],
                      plain.poses[f].local_rotations[msgs::kLeftShoulder + side]);
          }
        }
      }
      EXPECT_LT(largest_difference, 1e-6) << "m: the wrist is where the action alone puts it";
      EXPECT_GT(moved, 0.15) << "m: and that is not where the base's arm swing has it";
      ++checked;
    }
  }
  EXPECT_EQ(checked, 48);
  EXPECT_GE(actions.size(), 4u) << "the actions are drawn among wave, raise, punch, clap, reach";
}

TEST(LayeredClipTest, ThreeHundredLayeredClipsMeetTheQualityBounds) {
  ClipSamplerConfig config;
  config.layered_share = 1.0;
  const KinematicQuality q = MeasureMany(300, config, 20240602);
  EXPECT_EQ(q.clips, 300);
  ExpectQuality(q);
}

TEST(LayeredClipTest, TheSamplerDrawsLayeredClipsAsConfigured) {
  const std::set<std::string> bases = {
      "walk_forward", "walk_backward", "walk_sideways", "jog",  "run",
      "walk_curve",   "walk_circle",   "turn_in_place", "spin", "sidestep"};
  const std::set<std::string> actions = {"wave", "raise_arms", "punch", "clap", "reach_forward"};
  ClipSamplerConfig all;
  all.layered_share = 1.0;
  std::set<std::string> seen_bases, seen_actions;
  for (int i = 0; i < 400; ++i) {
    Rng rng = Rng::ForStream(8, static_cast<uint64_t>(i));
    const ClipSpec spec = SampleClipSpec(rng, all);
    ASSERT_EQ(spec.segments.size(), 1u);
    const SegmentSpec& segment = spec.segments[0];
    ASSERT_TRUE(segment.layer.has_value());
    EXPECT_EQ(bases.count(segment.family), 1u) << segment.family;
    EXPECT_EQ(actions.count(segment.layer->family), 1u) << segment.layer->family;
    seen_bases.insert(segment.family);
    seen_actions.insert(segment.layer->family);
    // At least 3 s, within the clip length, not stopping; the action fills most of it.
    const double seconds = MotionDuration(segment.params);
    EXPECT_GE(seconds, 3.0 - 1e-9);
    EXPECT_LE(seconds, all.max_seconds + 1e-9);
    if (const auto* walk = std::get_if<LocomotionParams>(&segment.params)) {
      EXPECT_FALSE(walk->stop_at_end);
    }
    const double acting = MotionDuration(segment.layer->params);
    EXPECT_LE(acting, seconds);
    EXPECT_GE(acting, seconds - 1.0) << segment.layer->family << " over " << segment.family;
  }
  EXPECT_EQ(seen_bases, bases);
  EXPECT_EQ(seen_actions, actions);

  // The families narrow both: bases among them, actions among them (or all when none is named).
  ClipSamplerConfig narrow;
  narrow.layered_share = 1.0;
  narrow.families = {"walk_forward", "wave", "jump_in_place"};
  ClipSamplerConfig walks_only = narrow;
  walks_only.families = {"walk_backward"};
  std::set<std::string> walk_actions;
  for (int i = 0; i < 100; ++i) {
    Rng a = Rng::ForStream(9, static_cast<uint64_t>(i));
    const ClipSpec spec = SampleClipSpec(a, narrow);
    EXPECT_EQ(spec.segments[0].family, "walk_forward");
    ASSERT_TRUE(spec.segments[0].layer.has_value());
    EXPECT_EQ(spec.segments[0].layer->family, "wave");
    Rng b = Rng::ForStream(9, static_cast<uint64_t>(i));
    const ClipSpec walk = SampleClipSpec(b, walks_only);
    EXPECT_EQ(walk.segments[0].family, "walk_backward");
    ASSERT_TRUE(walk.segments[0].layer.has_value());
    walk_actions.insert(walk.segments[0].layer->family);
  }
  EXPECT_EQ(walk_actions, actions);

  // A share draws about that share; families that cannot carry a layer give none.
  ClipSamplerConfig some;
  some.layered_share = 0.3;
  int layered = 0;
  for (int i = 0; i < 1000; ++i) {
    Rng rng = Rng::ForStream(10, static_cast<uint64_t>(i));
    layered += SampleClipSpec(rng, some).segments[0].layer.has_value();
  }
  EXPECT_NEAR(layered / 1000.0, 0.3, 0.045);
  ClipSamplerConfig jumps;
  jumps.layered_share = 1.0;
  jumps.families = {"jump_in_place", "wave"};
  for (int i = 0; i < 50; ++i) {
    Rng rng = Rng::ForStream(11, static_cast<uint64_t>(i));
    for (const SegmentSpec& segment : SampleClipSpec(rng, jumps).segments) {
      EXPECT_FALSE(segment.layer.has_value()) << segment.family;
    }
  }
}

TEST(LayeredClipTest, RejectsALayerThatIsNotAnArmActionAndABadShare) {
  ClipSpec spec;
  spec.segments.push_back({"walk_forward", LocomotionParams{}, SegmentLayer{"kick", KickParams{}}});
  try {
    SynthesizeClip(spec);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kick"), std::string::npos) << e.what();
  }
  for (double share : {-0.1, 1.5, std::nan("")}) {
    ClipSamplerConfig config;
    config.layered_share = share;
    Rng rng(1);
    EXPECT_THROW(SampleClipSpec(rng, config), std::invalid_argument) << share;
  }
}

}  // namespace
}  // namespace kinema::model
