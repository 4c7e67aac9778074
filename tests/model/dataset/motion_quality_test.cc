// The quality and realism measures on hand-built motions (oracles) and on the real clip.
#include "model/dataset/motion_quality.h"

#include <gtest/gtest.h>

#include <cmath>

#include "model/dataset/realism_report.h"
#include "model/motion/motion_codec.h"
#include "model/motion/rotation.h"
#include "tests/model/clip_data.h"

namespace kinema::model {
namespace {

constexpr double kFps = 30.0;

// A rest pose standing on the floor (neutral skeleton, legs straight), `frames` frames.
std::vector<SmplPose> Standing(int frames) {
  const Skeleton skeleton = NeutralSkeleton();
  SmplPose pose;
  pose.root_position = Eigen::Vector3d(0, 0.92, 0);
  ForwardKinematics(skeleton, pose.root_position, pose.local_rotations, &pose.positions);
  double low = 1e9;
  for (const auto& p : pose.positions) low = std::min(low, p.y());
  for (auto& p : pose.positions) p.y() -= low;
  pose.root_position = pose.positions[0];
  pose.fk_positions = pose.positions;
  return std::vector<SmplPose>(static_cast<size_t>(frames), pose);
}

TEST(MotionQualityTest, SlidingIsTheHorizontalSpeedOfPlantedJoints) {
  std::vector<SmplPose> poses = Standing(10);
  // The left foot slides 1 cm per frame along +Z (0.3 m/s) while labelled flat.
  for (int f = 0; f < 10; ++f) {
    poses[f].positions[7].z() += 0.01 * f;
    poses[f].positions[10].z() += 0.01 * f;
  }
  std::vector<FrameContacts> contacts(10, {FootContact::kFlat, FootContact::kFlat});
  const KinematicQuality q = MeasureKinematics(poses, contacts, NeutralSkeleton(), kFps);
  EXPECT_EQ(q.contact_samples, 18);  // 9 frame pairs x 2 feet
  EXPECT_NEAR(q.max_sliding, 0.3, 1e-9);
  EXPECT_NEAR(q.mean_sliding(), 0.15, 1e-9);
  // On the ball only the toe joint counts; in the air nothing does.
  for (auto& c : contacts) c = {FootContact::kNone, FootContact::kToe};
  EXPECT_EQ(MeasureKinematics(poses, contacts, NeutralSkeleton(), kFps).max_sliding, 0.0);
}

TEST(MotionQualityTest, HingeViolationsAndRanges) {
  std::vector<SmplPose> poses = Standing(3);
  poses[1].local_rotations[4] =
      Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  poses[2].local_rotations[19] =
      Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  poses[2].local_rotations[7] = Eigen::AngleAxisd(1.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const KinematicQuality q = MeasureKinematics(poses, {}, NeutralSkeleton(), kFps);
  EXPECT_EQ(q.knee_violations, 1) << "the left knee bent backwards";
  EXPECT_EQ(q.elbow_violations, 1) << "the right elbow flexes about +Y; -0.3 is hyperextension";
  EXPECT_EQ(q.range_violations, 1) << "ankle beyond 65 deg";
  // A forward knee flexion of 90 deg and a left elbow flexion (about -Y) are fine.
  std::vector<SmplPose> ok = Standing(2);
  ok[1].local_rotations[4] = Eigen::AngleAxisd(1.57, Eigen::Vector3d::UnitX()).toRotationMatrix();
  ok[1].local_rotations[18] = Eigen::AngleAxisd(1.2, -Eigen::Vector3d::UnitY()).toRotationMatrix();
  const KinematicQuality good = MeasureKinematics(ok, {}, NeutralSkeleton(), kFps);
  EXPECT_EQ(good.knee_violations + good.elbow_violations, 0);
}

TEST(MotionQualityTest, SpeedAccelerationAndFloorFromFiniteDifferences) {
  std::vector<SmplPose> poses = Standing(5);
  for (int f = 0; f < 5; ++f) poses[f].positions[21].x() += 0.5 * 0.1 * f * f;  // a = 0.1 m/frame^2
  poses[3].positions[11].y() = -0.02;
  const KinematicQuality q = MeasureKinematics(poses, {}, NeutralSkeleton(), kFps);
  EXPECT_NEAR(q.max_joint_acceleration, 0.1 * kFps * kFps, 1e-6);
  EXPECT_NEAR(q.max_joint_speed, std::max(0.35 * kFps, (0.02 + 0.0) * kFps), 1.0);
  EXPECT_NEAR(q.min_joint_height, -0.02, 1e-12);
}

TEST(MotionQualityTest, JumpDetectionOnABallisticHop) {
  // Stand 10 frames, fly 12 frames on a parabola 0.2 m forward, land, stand 10 frames.
  std::vector<SmplPose> poses = Standing(32);
  const double g = 9.81, flight = 12 / kFps, v = g * flight / 2;
  for (int f = 10; f < 32; ++f) {
    const double t = (f - 9) / kFps;
    const double rise = f < 22 ? v * t - 0.5 * g * t * t : 0.0;
    const double forward = f < 22 ? 0.2 * t / flight : 0.2;
    for (auto& p : poses[f].positions) p += Eigen::Vector3d(0, std::max(rise, 0.0), forward);
  }
  const JumpAnalysis a = AnalyzeJumps(poses, kFps);
  ASSERT_EQ(a.jumps.size(), 1u);
  const JumpEvent& e = a.jumps[0];
  EXPECT_NEAR(a.standing_pelvis_height, poses[0].positions[0].y(), 1e-12);
  EXPECT_NEAR(e.pelvis_rise, v * v / (2 * g), 0.01);
  EXPECT_NEAR(e.foot_clearance, v * v / (2 * g), 0.01);
  EXPECT_NEAR(e.hop_length, 0.2, 1e-9);
  EXPECT_NEAR(e.hop_direction, 0.0, 1e-9);
  // Airborne = more than 3 cm up: the frames above that height.
  int above = 0;
  for (int f = 10; f < 22; ++f)
    above += poses[f].positions[10].y() - poses[0].positions[10].y() > 0.03;
  EXPECT_NEAR(e.flight_time, above / kFps, 1e-9);
}

TEST(MotionQualityTest, TheRealClipHopsAsItsReadmeSays) {
  const std::vector<SmplPose> poses = DecodeSequence(testing::LoadClip());
  const JumpAnalysis a = AnalyzeJumps(poses, 60.0);
  // data/README.md: pelvis ~1.0 m standing, up to ~1.21 m; feet up to ~0.19 m.
  EXPECT_NEAR(a.standing_pelvis_height, 1.0, 0.03);
  EXPECT_GE(a.jumps.size(), 15u);
  double apex = 0.0;
  for (const JumpEvent& e : a.jumps) {
    apex = std::max(apex, a.standing_pelvis_height + e.pelvis_rise);
    EXPECT_GT(e.flight_time, 0.1);
    EXPECT_LT(e.flight_time, 0.6);
  }
  EXPECT_NEAR(apex, 1.25, 0.06);
  JumpStatistics stats;
  AddJumps(poses, 60.0, &stats);
  EXPECT_EQ(stats.flight_time.n, static_cast<int>(a.jumps.size()));
}

TEST(MotionQualityTest, RealismReportComparesBothSides) {
  RealismConfig config;
  config.real_clip = testing::DataPath("clip_000000_272.npy");
  config.jump_clips = 30;
  config.gait_clips = 10;
  const RealismReport report = BuildRealismReport(config);
  EXPECT_GT(report.real.flight_time.n, 10);
  EXPECT_GT(report.generated.flight_time.n, 20);
  // Generated jumps are in the real clip's range.
  EXPECT_NEAR(report.generated.flight_time.mean, report.real.flight_time.mean, 0.1);
  EXPECT_NEAR(report.generated.crouch_depth.mean, report.real.crouch_depth.mean, 0.07);
  ASSERT_EQ(report.gait.size(), 3u);
  const GaitStatistics& normal = report.gait[1];
  ASSERT_GT(normal.clips, 0);
  // Published free walking (Murray et al.; Bohannon 1997): ~1.3-1.5 m/s, 100-125 steps/min.
  EXPECT_GT(normal.cadence.mean, 100.0);
  EXPECT_LT(normal.cadence.mean, 125.0);
  EXPECT_GT(normal.pelvis_oscillation.mean, 0.03);
  EXPECT_LT(normal.pelvis_oscillation.mean, 0.07);
  const std::string text = FormatRealismReport(report);
  EXPECT_NE(text.find("Bohannon 1997"), std::string::npos);
  EXPECT_NE(text.find("| flight time |"), std::string::npos);
}

}  // namespace
}  // namespace kinema::model
