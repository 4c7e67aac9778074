// The procedural motion generator: kinematic quality over thousands of clips, what each family
// does, the codec round trip, two- and three-segment continuity, determinism and bad input.
#include "model/dataset/clip.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "model/dataset/motion_quality.h"
#include "model/motion/motion_codec.h"
#include "model/motion/rotation.h"
#include "tests/model/dataset/clip_quality.h"

namespace kinema::model {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFps = kSynthesisFps;

// Body yaw (+ = left, counter-clockwise from above) of a pose's root, rad.
double Yaw(const SmplPose& pose) { return -HeadingAngle(pose.local_rotations[0]); }

// Total yaw change over a clip, unwrapped, rad.
double TotalTurn(const SynthesizedClip& clip) {
  double total = 0.0;
  for (size_t i = 1; i < clip.poses.size(); ++i) {
    double d = Yaw(clip.poses[i]) - Yaw(clip.poses[i - 1]);
    d = std::remainder(d, 2.0 * kPi);
    total += d;
  }
  return total;
}

// Mean facing over a clip, rad (+ = left).
double MeanYaw(const SynthesizedClip& clip) {
  double s = 0.0, c = 0.0;
  for (const SmplPose& pose : clip.poses) {
    s += std::sin(Yaw(pose));
    c += std::cos(Yaw(pose));
  }
  return std::atan2(s, c);
}

SynthesizedClip One(const MotionParams& params, BodyStyle style = {}) {
  ClipSpec spec;
  spec.style = style;
  spec.segments.push_back({"test", params});
  return SynthesizeClip(spec);
}

TEST(MotionSynthesisTest, KinematicQualityOverThreeThousandMixedClips) {
  ClipSamplerConfig config;  // 2-10 s, 35 % two-segment clips, every family
  const KinematicQuality q = MeasureMany(3000, config, 20240601);
  EXPECT_EQ(q.clips, 3000);
  ExpectQuality(q);
  RecordProperty("frames", std::to_string(q.frames));
  std::printf(
      "3000 clips, %lld frames: sliding mean %.5f max %.5f m/s, lowest joint %.4f m, joint speed "
      "<= %.2f m/s, acceleration <= %.1f m/s^2, angular speed <= %.1f rad/s, violations %lld/%lld/"
      "%lld, pelvis ratio %.2f-%.2f\n",
      static_cast<long long>(q.frames), q.mean_sliding(), q.max_sliding, q.min_joint_height,
      q.max_joint_speed, q.max_joint_acceleration, q.max_angular_speed,
      static_cast<long long>(q.knee_violations), static_cast<long long>(q.elbow_violations),
      static_cast<long long>(q.range_violations), q.min_pelvis_ratio, q.max_pelvis_ratio);
}

TEST(MotionSynthesisTest, EveryFamilyMeetsTheQualityBoundsAlone) {
  for (const MotionFamily& family : MotionFamilies()) {
    SCOPED_TRACE(std::string(family.name));
    ClipSamplerConfig config;
    config.families = {std::string(family.name)};
    config.two_segment_fraction = 0.0;
    ExpectQuality(MeasureMany(40, config, 7), /*mostly_planted=*/false);
  }
}

TEST(MotionSynthesisTest, WalkForwardMovesForwardAtTheStatedSpeed) {
  for (double speed : {0.7, 1.3, 1.9}) {
    LocomotionParams p;
    p.speed = speed;
    p.duration = 6.0;
    p.start_moving = true;
    const SynthesizedClip clip = One(p);
    // Frame 0 faces +Z with its pelvic rotation (a few degrees of yaw): travel is measured in
    // the frame of the mean facing.
    const Eigen::Vector3d d = RotationY(-MeanYaw(clip)) *
                              (clip.poses.back().positions[0] - clip.poses.front().positions[0]);
    const double seconds = (clip.poses.size() - 1) / kFps;
    EXPECT_NEAR(d.z() / seconds, speed, 0.05 * speed) << "forward is +Z";
    EXPECT_LT(std::abs(d.x()), 0.1);
    EXPECT_LT(std::abs(MeanYaw(clip)), 0.1);
    const GaitStats g = MeasureGait(clip.poses, clip.contacts, kFps);
    EXPECT_GT(g.strides, 4);
    EXPECT_NEAR(g.stride_length * g.cadence / 120.0, speed, 0.08 * speed);
  }
}

TEST(MotionSynthesisTest, LocomotionDirections) {
  struct Case {
    TravelDirection direction;
    Gait gait;
    double speed;
    Eigen::Vector3d expected;  // unit direction of travel, world (facing +Z at frame 0)
  };
  const Case cases[] = {
      {TravelDirection::kBackward, Gait::kWalk, 0.8, {0, 0, -1}},
      {TravelDirection::kLeft, Gait::kWalk, 0.4, {1, 0, 0}},
      {TravelDirection::kRight, Gait::kWalk, 0.4, {-1, 0, 0}},
      {TravelDirection::kForward, Gait::kJog, 2.5, {0, 0, 1}},
      {TravelDirection::kForward, Gait::kRun, 4.0, {0, 0, 1}},
  };
  for (const Case& c : cases) {
    LocomotionParams p;
    p.direction = c.direction;
    p.gait = c.gait;
    p.speed = c.speed;
    p.step_width = c.direction == TravelDirection::kLeft || c.direction == TravelDirection::kRight
                       ? 0.38
                       : 0.08;
    p.duration = 5.0;
    p.start_moving = true;
    const SynthesizedClip clip = One(p);
    const Eigen::Vector3d d = RotationY(-MeanYaw(clip)) *
                              (clip.poses.back().positions[0] - clip.poses.front().positions[0]);
    const double seconds = (clip.poses.size() - 1) / kFps;
    EXPECT_NEAR(d.dot(c.expected) / seconds, c.speed, 0.07 * c.speed);
    EXPECT_NEAR(TotalTurn(clip), 0.0, 0.25) << "no turning beyond the pelvic rotation";
  }
  // Running has a flight phase; walking never does.
  LocomotionParams run;
  run.gait = Gait::kRun;
  run.speed = 4.0;
  run.start_moving = true;
  const SynthesizedClip running = One(run);
  int flight = 0;
  for (const FrameContacts& c : running.contacts) {
    flight += c[0] == FootContact::kNone && c[1] == FootContact::kNone;
  }
  EXPECT_GT(flight, static_cast<int>(running.contacts.size()) / 10);
}

TEST(MotionSynthesisTest, TurningLeftIsCounterClockwiseFromAbove) {
  // Facing +Z with Y up, a left turn rotates the facing toward +X: +angle about +Y.
  for (double degrees : {90.0, -90.0, 45.0, 180.0}) {
    TurnParams p;
    p.angle = degrees * kPi / 180.0;
    p.duration = 2.0;
    const SynthesizedClip clip = One(p);
    EXPECT_NEAR(TotalTurn(clip) * 180.0 / kPi, degrees, 5.0);
    const Eigen::Vector3d forward = clip.poses.back().local_rotations[0].col(2);
    if (degrees == 90.0) {
      EXPECT_GT(forward.x(), 0.95);
    } else if (degrees == -90.0) {
      EXPECT_LT(forward.x(), -0.95);
    }
    // Turning in place: the pelvis stays over the spot.
    const Eigen::Vector3d d = clip.poses.back().positions[0] - clip.poses.front().positions[0];
    EXPECT_LT(std::hypot(d.x(), d.z()), 0.12);
  }
  TurnParams spin;
  spin.spin = true;
  spin.angle = -2.0 * kPi;  // clockwise, one full turn
  spin.duration = 1.8;
  EXPECT_NEAR(TotalTurn(One(spin)) * 180.0 / kPi, -360.0, 8.0);
}

TEST(MotionSynthesisTest, CurvesAndCirclesTurnTheWayTheySay) {
  LocomotionParams p;
  p.path = PathShape::kCircle;
  p.speed = 1.0;
  p.turn_rate = 1.0 / 1.2;  // left, radius 1.2 m
  p.duration = 9.0;
  p.start_moving = true;
  const SynthesizedClip circle = One(p);
  EXPECT_NEAR(TotalTurn(circle), p.turn_rate * (circle.poses.size() - 1) / kFps, 0.15);
  // The path stays on a circle of that radius: the farthest point is about a diameter away.
  double farthest = 0.0;
  for (const SmplPose& pose : circle.poses) {
    const Eigen::Vector3d d = pose.positions[0] - circle.poses.front().positions[0];
    farthest = std::max(farthest, std::hypot(d.x(), d.z()));
  }
  EXPECT_NEAR(farthest, 2.4, 0.25);
  p.path = PathShape::kCurve;
  p.turn_rate = -0.4;
  p.duration = 5.0;
  EXPECT_LT(TotalTurn(One(p)), -1.2);  // right = clockwise
}

// Highest point of a joint relative to another over a clip, m.
double MaxAbove(const SynthesizedClip& clip, int joint, int reference) {
  double best = -1e9;
  for (const SmplPose& pose : clip.poses) {
    best = std::max(best, pose.positions[joint].y() - pose.positions[reference].y());
  }
  return best;
}

TEST(MotionSynthesisTest, GesturesUseTheNamedLimbs) {
  WaveParams wave;
  wave.hand = Side::kRight;
  const SynthesizedClip waving = One(wave);
  EXPECT_GT(MaxAbove(waving, msgs::kRightWrist, msgs::kRightShoulder), 0.15);
  EXPECT_LT(MaxAbove(waving, msgs::kLeftWrist, msgs::kLeftShoulder), -0.3);

  RaiseArmsParams raise;
  raise.arms = Side::kBoth;
  raise.style = RaiseStyle::kOverhead;
  const SynthesizedClip raising = One(raise);
  EXPECT_GT(MaxAbove(raising, msgs::kLeftWrist, msgs::kHead), 0.2);
  EXPECT_GT(MaxAbove(raising, msgs::kRightWrist, msgs::kHead), 0.2);

  PunchParams punch;
  punch.hand = Side::kLeft;
  const SynthesizedClip punching = One(punch);
  double reach = 0.0;
  for (const SmplPose& pose : punching.poses) {
    reach = std::max(
        reach, pose.positions[msgs::kLeftWrist].z() - pose.positions[msgs::kLeftShoulder].z());
  }
  EXPECT_GT(reach, 0.3) << "the left fist extends forward";

  ClapParams clap;
  clap.count = 4;
  const SynthesizedClip clapping = One(clap);
  int claps = 0;
  bool together = false;
  for (const SmplPose& pose : clapping.poses) {
    const double gap =
        (pose.positions[msgs::kLeftWrist] - pose.positions[msgs::kRightWrist]).norm();
    if (!together && gap < 0.12) {
      ++claps;
      together = true;
    } else if (together && gap > 0.16) {
      together = false;
    }
  }
  EXPECT_EQ(claps, 4);

  ReachParams reach_params;
  reach_params.hand = Side::kRight;
  const SynthesizedClip reaching = One(reach_params);
  double forward = 0.0;
  for (const SmplPose& pose : reaching.poses) {
    forward = std::max(
        forward, pose.positions[msgs::kRightWrist].z() - pose.positions[msgs::kRightShoulder].z());
  }
  EXPECT_GT(forward, 0.35);
}

TEST(MotionSynthesisTest, KickRaisesTheNamedFootAndKeepsTheOtherPlanted) {
  KickParams p;
  p.leg = Side::kRight;
  p.height = 0.7;
  const SynthesizedClip clip = One(p);
  double top = 0.0;
  for (const SmplPose& pose : clip.poses)
    top = std::max(top, pose.positions[msgs::kRightAnkle].y());
  EXPECT_NEAR(top, 0.7, 0.15);
  for (const FrameContacts& c : clip.contacts) EXPECT_EQ(c[0], FootContact::kFlat);
  const Eigen::Vector3d moved =
      clip.poses.back().positions[msgs::kLeftFoot] - clip.poses.front().positions[msgs::kLeftFoot];
  EXPECT_LT(moved.norm(), 1e-9);
}

TEST(MotionSynthesisTest, JumpsLeaveTheFloorAndTravel) {
  JumpParams p;
  p.count = 2;
  p.distance = 0.6;
  p.height = 0.15;
  const SynthesizedClip clip = One(p);
  const JumpAnalysis analysis = AnalyzeJumps(clip.poses, kFps);
  ASSERT_EQ(analysis.jumps.size(), 2u);
  for (const JumpEvent& e : analysis.jumps) {
    EXPECT_NEAR(e.hop_length, 0.6, 0.08);
    EXPECT_NEAR(e.hop_direction, 0.0, 0.2) << "forward";
    EXPECT_NEAR(e.flight_time, 2.0 * std::sqrt(2.0 * 0.15 / 9.81), 0.08);
  }
  // Sideways to the left is +X.
  p.direction = 0.5 * kPi;
  p.count = 1;
  const SynthesizedClip left = One(p);
  EXPECT_NEAR(left.poses.back().positions[0].x() - left.poses.front().positions[0].x(), 0.6, 0.1);
}

TEST(MotionSynthesisTest, SquatsCrouchesAndSidestepsMoveThePelvisAsAsked) {
  SquatParams squat;
  squat.depth = 0.35;
  const SynthesizedClip squatting = One(squat);
  double low = 1e9;
  for (const SmplPose& pose : squatting.poses) low = std::min(low, pose.positions[0].y());
  EXPECT_NEAR(squatting.poses.front().positions[0].y() - low, 0.35, 0.04);

  SidestepParams side;
  side.direction = TravelDirection::kRight;
  side.count = 2;
  side.step_length = 0.4;
  const SynthesizedClip stepping = One(side);
  EXPECT_NEAR(stepping.poses.back().positions[0].x() - stepping.poses.front().positions[0].x(),
              -0.8, 0.05);

  IdleParams idle;
  const SynthesizedClip standing = One(idle);
  for (size_t i = 0; i < standing.poses.size(); ++i) {
    for (int joint : {msgs::kLeftFoot, msgs::kRightFoot, msgs::kLeftAnkle, msgs::kRightAnkle}) {
      EXPECT_LT((standing.poses[i].positions[joint] - standing.poses[0].positions[joint]).norm(),
                1e-9);
    }
  }
}

TEST(MotionSynthesisTest, CodecRoundTripIsExact) {
  ClipSamplerConfig config;
  for (int i = 0; i < 40; ++i) {
    Rng rng = Rng::ForStream(99, static_cast<uint64_t>(i));
    const SynthesizedClip clip = SynthesizeClip(SampleClipSpec(rng, config));
    const FeatureMatrix features = EncodeSequence(clip.poses);
    ASSERT_EQ(features.cols(), kFeatureDim);
    DecoderConfig decoder;
    decoder.measure_skeleton = true;
    const std::vector<SmplPose> decoded = DecodeSequence(features, decoder);
    // Decoding starts at the x/z origin facing +Z with the lowest joint on the floor: the
    // generated clip already does (frame 0 re-originated, floor at y = 0).
    const double floor_shift = [&] {
      double low = 1e9;
      for (const SmplPose& p : clip.poses) {
        for (const auto& q : p.positions) low = std::min(low, q.y());
      }
      return low;
    }();
    double position_error = 0.0, rotation_error = 0.0, fk_error = 0.0;
    for (size_t f = 0; f < clip.poses.size(); ++f) {
      for (int j = 0; j < kJointCount; ++j) {
        Eigen::Vector3d expected = clip.poses[f].positions[j];
        expected.y() -= floor_shift;
        expected.x() -= clip.poses[0].positions[0].x();
        expected.z() -= clip.poses[0].positions[0].z();
        position_error = std::max(position_error, (decoded[f].positions[j] - expected).norm());
        fk_error =
            std::max(fk_error, (decoded[f].fk_positions[j] - decoded[f].positions[j]).norm());
        rotation_error = std::max(
            rotation_error,
            RotationAngleBetween(decoded[f].local_rotations[j], clip.poses[f].local_rotations[j]));
      }
    }
    EXPECT_LT(position_error, 1e-6);
    EXPECT_LT(rotation_error, 1e-4) << "the 6D rows of the quaternion-synced rotations";
    EXPECT_LT(fk_error, 1e-4) << "route A and route B agree: positions are FK of the rotations";
  }
}

TEST(MotionSynthesisTest, FollowUpsPutTheNamedFamiliesAfterLocomotionAndZeroChangesNothing) {
  ClipSamplerConfig plain;
  plain.two_segment_fraction = 1.0;
  ClipSamplerConfig follow = plain;
  follow.follow_locomotion_share = 1.0;
  follow.follow_locomotion_families = {"turn_in_place", "wave"};
  ClipSamplerConfig zero = plain;
  zero.follow_locomotion_share = 0.0;
  zero.follow_locomotion_families = {"wave"};
  int pairs = 0;
  for (int i = 0; i < 200; ++i) {
    Rng a = Rng::ForStream(9, static_cast<uint64_t>(i));
    Rng b = Rng::ForStream(9, static_cast<uint64_t>(i));
    const ClipSpec before = SampleClipSpec(a, plain);
    const ClipSpec same = SampleClipSpec(b, zero);
    ASSERT_EQ(before.segments.size(), same.segments.size());
    for (size_t k = 0; k < before.segments.size(); ++k) {
      EXPECT_EQ(before.segments[k].family, same.segments[k].family) << i;
    }
    Rng c = Rng::ForStream(9, static_cast<uint64_t>(i));
    const ClipSpec spec = SampleClipSpec(c, follow);
    if (spec.segments.size() != 2) continue;  // a pair too long for 10 s keeps its first
    ++pairs;
    EXPECT_TRUE(std::holds_alternative<LocomotionParams>(spec.segments[0].params))
        << spec.segments[0].family;
    EXPECT_TRUE(spec.segments[1].family == "turn_in_place" || spec.segments[1].family == "wave")
        << spec.segments[1].family;
  }
  EXPECT_GT(pairs, 150);
  follow.follow_locomotion_families = {"moonwalk"};
  Rng d = Rng::ForStream(9, 0);
  EXPECT_THROW(SampleClipSpec(d, follow), std::invalid_argument);
}

TEST(MotionSynthesisTest, AFamilyWeightDrawsThatFamilyMoreOftenAndOneChangesNothing) {
  ClipSamplerConfig plain;
  plain.two_segment_fraction = 0.0;
  ClipSamplerConfig ones = plain;
  ones.family_weights = {{"turn_in_place", 1.0}};
  ClipSamplerConfig more = plain;
  more.family_weights = {{"turn_in_place", 4.0}};
  int plain_turns = 0, more_turns = 0;
  const int clips = 2000;
  for (int i = 0; i < clips; ++i) {
    Rng a = Rng::ForStream(5, static_cast<uint64_t>(i));
    Rng b = Rng::ForStream(5, static_cast<uint64_t>(i));
    Rng c = Rng::ForStream(5, static_cast<uint64_t>(i));
    const ClipSpec before = SampleClipSpec(a, plain);
    const ClipSpec same = SampleClipSpec(b, ones);
    ASSERT_EQ(before.segments[0].family, same.segments[0].family) << i;
    plain_turns += before.segments[0].family == "turn_in_place";
    more_turns += SampleClipSpec(c, more).segments[0].family == "turn_in_place";
  }
  // The registry gives turns 1.0 of 19.6: about 5 % of the clips. Four times that weight is
  // 4.0 of 22.6: about 18 %.
  EXPECT_NEAR(plain_turns / static_cast<double>(clips), 1.0 / 19.6, 0.015);
  EXPECT_NEAR(more_turns / static_cast<double>(clips), 4.0 / 22.6, 0.025);
  for (const auto& [name, factor] : std::vector<std::pair<std::string, double>>{
           {"moonwalk", 2.0}, {"spin", 0.0}, {"spin", -1.0}, {"spin", std::nan("")}}) {
    ClipSamplerConfig bad = plain;
    bad.family_weights = {{name, factor}};
    Rng d = Rng::ForStream(5, 0);
    EXPECT_THROW(SampleClipSpec(d, bad), std::invalid_argument) << name << " " << factor;
  }
}

// Horizontal pelvis speed around frame f (central difference over +-2 frames), m/s.
double PelvisSpeedAt(const SynthesizedClip& clip, int f) {
  const int a = std::max(0, f - 2), b = std::min<int>(clip.poses.size() - 1, f + 2);
  const Eigen::Vector3d d = clip.poses[b].positions[0] - clip.poses[a].positions[0];
  return std::hypot(d.x(), d.z()) * clip.fps / std::max(1, b - a);
}

TEST(MotionSynthesisTest, AFollowUpTurnDrawnMovingBeginsMidStride) {
  ClipSamplerConfig stopping;
  stopping.two_segment_fraction = 1.0;
  stopping.follow_locomotion_share = 1.0;
  stopping.follow_locomotion_families = {"turn_in_place"};
  ClipSamplerConfig moving = stopping;
  moving.follow_moving_share = 1.0;
  int pairs = 0, mid_stride = 0;
  std::vector<KinematicQuality> quality;
  for (int i = 0; i < 40; ++i) {
    Rng a = Rng::ForStream(11, static_cast<uint64_t>(i));
    Rng b = Rng::ForStream(11, static_cast<uint64_t>(i));
    const ClipSpec stop_spec = SampleClipSpec(a, stopping);
    const ClipSpec move_spec = SampleClipSpec(b, moving);
    if (move_spec.segments.size() != 2 || stop_spec.segments.size() != 2) continue;
    ++pairs;
    const auto& walk = std::get<LocomotionParams>(move_spec.segments[0].params);
    EXPECT_FALSE(walk.stop_at_end) << i;
    EXPECT_TRUE(std::get<LocomotionParams>(stop_spec.segments[0].params).stop_at_end) << i;
    const SynthesizedClip move = SynthesizeClip(move_spec);
    const SynthesizedClip stop = SynthesizeClip(stop_spec);
    quality.push_back(MeasureKinematics(move.poses, move.contacts, move.skeleton, move.fps));
    // Still moving at the switch (half-way through the cross-fade: about half the speed), where
    // the stopping clip stands.
    EXPECT_LT(PelvisSpeedAt(stop, stop.switch_frame), 0.05) << i;
    if (PelvisSpeedAt(move, move.switch_frame) > 0.35 * walk.speed) ++mid_stride;
    // And the turn still turns by its angle over its own segment.
    SynthesizedClip turn = move;
    turn.poses.erase(turn.poses.begin(), turn.poses.begin() + move.switch_frame);
    const double angle = std::get<TurnParams>(move_spec.segments[1].params).angle;
    EXPECT_NEAR(TotalTurn(turn), angle, 0.35) << i << ": " << move_spec.segments[1].family;
  }
  EXPECT_GT(pairs, 25);
  EXPECT_GT(mid_stride, pairs * 9 / 10) << "follow-up turns drawn moving begin mid-stride";
  KinematicQuality total;
  for (const KinematicQuality& q : quality) total.Merge(q);
  ExpectQuality(total);
}

TEST(MotionSynthesisTest, TwoSegmentClipsAreContinuousAtTheSwitch) {
  ClipSamplerConfig config;
  config.two_segment_fraction = 1.0;
  int clips = 0;
  double worst_jump = 0.0, worst_acceleration = 0.0;
  for (int i = 0; i < 300; ++i) {
    Rng rng = Rng::ForStream(5, static_cast<uint64_t>(i));
    const ClipSpec spec = SampleClipSpec(rng, config);
    // (A pair that cannot fit in 10 s falls back to its first segment.)
    if (spec.segments.size() != 2) continue;
    const SynthesizedClip clip = SynthesizeClip(spec);
    ASSERT_EQ(clip.segments.size(), 2u);
    const int s = clip.switch_frame;
    ASSERT_EQ(s, clip.segments[1].begin_frame);
    ASSERT_EQ(clip.segments[0].end_frame, s);
    ASSERT_EQ(clip.segments[1].end_frame, static_cast<int>(clip.poses.size()));
    EXPECT_GE(clip.poses.size(), 40u);
    EXPECT_LE(clip.poses.size(), 300u) << "within the training window of 300 frames";
    ++clips;
    for (int f = std::max(1, s - 3); f <= std::min<int>(s + 3, clip.poses.size() - 2); ++f) {
      for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Vector3d& a = clip.poses[f - 1].positions[j];
        const Eigen::Vector3d& b = clip.poses[f].positions[j];
        const Eigen::Vector3d& c = clip.poses[f + 1].positions[j];
        worst_jump = std::max(worst_jump, (b - a).norm());
        worst_acceleration = std::max(worst_acceleration, (c - 2 * b + a).norm() * kFps * kFps);
      }
    }
    // A segment that hands over standing leaves both feet flat at the switch (two gait segments,
    // walking or turning, run as one gait and may step through it).
    const auto gait = [](const MotionParams& p) {
      return std::holds_alternative<LocomotionParams>(p) || std::holds_alternative<TurnParams>(p);
    };
    const bool moving_on = gait(spec.segments[0].params) && gait(spec.segments[1].params);
    if (!moving_on) {
      EXPECT_EQ(clip.contacts[static_cast<size_t>(s - 1)][0], FootContact::kFlat);
      EXPECT_EQ(clip.contacts[static_cast<size_t>(s - 1)][1], FootContact::kFlat);
    }
  }
  EXPECT_GT(clips, 250);
  EXPECT_LT(worst_jump * kFps, 14.0) << "m/s across the switch (running feet reach ~10)";
  EXPECT_LT(worst_acceleration, 150.0) << "m/s^2 across the switch";
}

// The largest frame-to-frame joint displacement and acceleration within 3 frames of frame s.
void MeasureSwitch(const SynthesizedClip& clip, int s, double* jump, double* acceleration) {
  for (int f = std::max(1, s - 3); f <= std::min<int>(s + 3, clip.poses.size() - 2); ++f) {
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector3d& a = clip.poses[f - 1].positions[j];
      const Eigen::Vector3d& b = clip.poses[f].positions[j];
      const Eigen::Vector3d& c = clip.poses[f + 1].positions[j];
      *jump = std::max(*jump, (b - a).norm());
      *acceleration = std::max(*acceleration, (c - 2 * b + a).norm() * kFps * kFps);
    }
  }
}

TEST(MotionSynthesisTest, ThreeSegmentClipsAreContinuousAtBothSwitchesAndFitTheClip) {
  ClipSamplerConfig config;
  config.three_segment_share = 1.0;
  int clips = 0;
  double worst_jump = 0.0, worst_acceleration = 0.0;
  for (int i = 0; i < 300; ++i) {
    Rng rng = Rng::ForStream(6, static_cast<uint64_t>(i));
    const ClipSpec spec = SampleClipSpec(rng, config);
    ASSERT_GE(spec.segments.size(), 2u) << "a third that does not fit is dropped, no more";
    double seconds = 0.0;
    for (const SegmentSpec& segment : spec.segments) seconds += MotionDuration(segment.params);
    EXPECT_LE(seconds, config.max_seconds) << i;
    if (spec.segments.size() != 3) continue;
    const SynthesizedClip clip = SynthesizeClip(spec);
    ASSERT_EQ(clip.segments.size(), 3u);
    ASSERT_EQ(clip.switch_frames.size(), 2u);
    EXPECT_EQ(clip.switch_frame, clip.switch_frames[0]);
    for (size_t k = 1; k < 3; ++k) {
      EXPECT_EQ(clip.switch_frames[k - 1], clip.segments[k].begin_frame);
      EXPECT_EQ(clip.segments[k - 1].end_frame, clip.segments[k].begin_frame);
    }
    ASSERT_EQ(clip.segments[2].end_frame, static_cast<int>(clip.poses.size()));
    EXPECT_LE(clip.poses.size(), 300u) << "within --max-seconds and the training window";
    ++clips;
    const auto gait = [](const MotionParams& p) {
      return std::holds_alternative<LocomotionParams>(p) || std::holds_alternative<TurnParams>(p);
    };
    for (size_t k = 1; k < 3; ++k) {
      const int s = clip.switch_frames[k - 1];
      MeasureSwitch(clip, s, &worst_jump, &worst_acceleration);
      // A segment that hands over standing leaves both feet flat (a spin may end on the ball of
      // a foot, as it does alone).
      const auto* turn = std::get_if<TurnParams>(&spec.segments[k - 1].params);
      const bool spin = turn != nullptr && turn->spin;
      if (!spin && !(gait(spec.segments[k - 1].params) && gait(spec.segments[k].params))) {
        EXPECT_EQ(clip.contacts[static_cast<size_t>(s - 1)][0], FootContact::kFlat) << i;
        EXPECT_EQ(clip.contacts[static_cast<size_t>(s - 1)][1], FootContact::kFlat) << i;
      }
    }
  }
  EXPECT_GT(clips, 250);
  EXPECT_LT(worst_jump * kFps, 14.0) << "m/s across a switch";
  // A walk handing over to a run reaches ~200 m/s^2 at the knee, in two-segment clips too; three
  // segments have twice the switches, and more of them between gaits.
  EXPECT_LT(worst_acceleration, 250.0) << "m/s^2 across a switch";
}

TEST(MotionSynthesisTest, ThreeHundredThreeSegmentClipsMeetTheQualityBounds) {
  ClipSamplerConfig config;
  config.three_segment_share = 1.0;
  const KinematicQuality q = MeasureMany(300, config, 20240603);
  EXPECT_EQ(q.clips, 300);
  ExpectQuality(q);
}

TEST(MotionSynthesisTest, ThreeLocomotionSegmentsKeepMovingThroughBothSwitches) {
  LocomotionParams walk;
  walk.speed = 1.3;
  walk.duration = 3.0;
  walk.start_moving = true;
  LocomotionParams jog = walk;
  jog.gait = Gait::kJog;
  jog.speed = 2.5;
  jog.start_moving = false;
  LocomotionParams slow = walk;
  slow.speed = 0.8;
  slow.start_moving = false;
  slow.stop_at_end = true;
  ClipSpec spec;
  spec.segments = {{"walk_forward", walk}, {"jog", jog}, {"walk_forward", slow}};
  const SynthesizedClip clip = SynthesizeClip(spec);
  ASSERT_EQ(clip.switch_frames.size(), 2u);
  EXPECT_GT(PelvisSpeedAt(clip, clip.switch_frames[0]), 1.2) << "walk into jog, mid-stride";
  EXPECT_GT(PelvisSpeedAt(clip, clip.switch_frames[1]), 1.0) << "jog into walk, mid-stride";
  EXPECT_LT(PelvisSpeedAt(clip, static_cast<int>(clip.poses.size()) - 3), 0.05) << "stops";
  ExpectQuality(MeasureKinematics(clip.poses, clip.contacts, clip.skeleton, clip.fps));
}

TEST(MotionSynthesisTest, TheThreeSegmentShareDrawsAboutThatShare) {
  ClipSamplerConfig config;
  config.three_segment_share = 0.3;
  int three = 0;
  for (int i = 0; i < 1000; ++i) {
    Rng rng = Rng::ForStream(12, static_cast<uint64_t>(i));
    three += SampleClipSpec(rng, config).segments.size() == 3;
  }
  // 30 % drawn, a few of them losing a third that does not fit.
  EXPECT_NEAR(three / 1000.0, 0.28, 0.05);
  ClipSamplerConfig short_clips = config;
  short_clips.three_segment_share = 1.0;
  short_clips.max_seconds = 4.0;  // too short for three segments
  for (int i = 0; i < 100; ++i) {
    Rng rng = Rng::ForStream(12, static_cast<uint64_t>(i));
    EXPECT_LE(SampleClipSpec(rng, short_clips).segments.size(), 2u);
  }
  for (double share : {-0.5, 2.0}) {
    ClipSamplerConfig bad;
    bad.three_segment_share = share;
    Rng rng(2);
    EXPECT_THROW(SampleClipSpec(rng, bad), std::invalid_argument) << share;
  }
}

TEST(MotionSynthesisTest, SameSpecGivesBitIdenticalPoses) {
  Rng a = Rng::ForStream(3, 17), b = Rng::ForStream(3, 17);
  const SynthesizedClip x = SynthesizeClip(SampleClipSpec(a, {}));
  const SynthesizedClip y = SynthesizeClip(SampleClipSpec(b, {}));
  ASSERT_EQ(x.poses.size(), y.poses.size());
  for (size_t f = 0; f < x.poses.size(); ++f) {
    for (int j = 0; j < kJointCount; ++j) {
      ASSERT_EQ(x.poses[f].positions[j], y.poses[f].positions[j]);
      ASSERT_EQ(x.poses[f].local_rotations[j], y.poses[f].local_rotations[j]);
    }
  }
}

TEST(MotionSynthesisTest, EveryFamilyIsSampledWithinItsBudget) {
  const std::vector<MotionFamily> families = MotionFamilies();
  EXPECT_GE(families.size(), 14u);
  for (const MotionFamily& family : families) {
    for (int i = 0; i < 50; ++i) {
      Rng rng = Rng::ForStream(1, static_cast<uint64_t>(i));
      const SegmentBudget budget{2.0, 10.0, false, true};
      const double d = MotionDuration(family.sample(rng, budget));
      EXPECT_GE(d, 2.0 - 1e-9) << family.name;
      EXPECT_LE(d, 10.0 + 1e-9) << family.name;
    }
  }
}

TEST(MotionSynthesisTest, RejectsBadSpecsAndNames) {
  ClipSpec empty;
  EXPECT_THROW(SynthesizeClip(empty), std::invalid_argument);
  ClipSpec four;
  four.segments.assign(4, {"idle", IdleParams{}});
  EXPECT_THROW(SynthesizeClip(four), std::invalid_argument);
  ClipSpec scaled;
  scaled.segments.push_back({"idle", IdleParams{}});
  scaled.style.body_scale = 3.0;
  EXPECT_THROW(SynthesizeClip(scaled), std::invalid_argument);
  Rng rng(1);
  ClipSamplerConfig unknown;
  unknown.families = {"moonwalk"};
  try {
    SampleClipSpec(rng, unknown);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("moonwalk"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("walk_forward"), std::string::npos) << "lists valid names";
  }
  ClipSamplerConfig long_clips;
  long_clips.max_seconds = 20.0;
  EXPECT_THROW(SampleClipSpec(rng, long_clips), std::invalid_argument);
}

}  // namespace
}  // namespace kinema::model
