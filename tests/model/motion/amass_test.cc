#include "model/motion/amass.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <limits>

#include "model/motion/motion_codec.h"
#include "model/motion/rotation.h"
#include "tests/model/clip_data.h"

namespace kinema::model {
namespace {

using testing::DataPath;

const std::string kAmass = DataPath("amass_sample_smplh.npz");

struct Group {
  const char* name;
  int begin;
  int end;
};
constexpr Group kGroups[] = {{"root velocity", 0, 2},
                             {"heading change", 2, 8},
                             {"positions", 8, 74},
                             {"velocities", 74, 140},
                             {"rotations", 140, 272}};

// Max |a - b| per channel group, printed; returns the worst group error among `exact` groups.
std::vector<double> GroupErrors(const FeatureMatrix& a, const FeatureMatrix& b,
                                const std::string& what) {
  std::vector<double> errors;
  for (const Group& g : kGroups) {
    const double e =
        (a.middleCols(g.begin, g.end - g.begin) - b.middleCols(g.begin, g.end - g.begin))
            .cwiseAbs()
            .maxCoeff();
    std::cout << "[measured] " << what << ": " << g.name << " max |error| = " << e << "\n";
    errors.push_back(e);
  }
  return errors;
}

std::vector<SmplPose> First(std::vector<SmplPose> poses, size_t n) {
  poses.resize(n);
  return poses;
}

AmassImportOptions At(double fps) {
  AmassImportOptions options;
  options.target_fps = fps;
  return options;
}

TEST(AmassTest, ImportsTheRealSampleAtTheRequestedRates) {
  const AmassMotion m60 = ImportAmass(kAmass, At(60.0));
  EXPECT_EQ(m60.source_fps, 120.0);
  EXPECT_EQ(m60.source_frames, 2575);
  EXPECT_EQ(m60.fps, 60.0);
  EXPECT_EQ(m60.poses.size(), 1288u);  // frames 0, 2, ..., 2574
  ASSERT_EQ(m60.betas.size(), 16u);
  EXPECT_NEAR(m60.betas[0], 1.6887, 1e-4);
  const AmassMotion m30 = ImportAmass(kAmass);
  EXPECT_EQ(m30.fps, 30.0);
  EXPECT_EQ(m30.poses.size(), 644u);  // frames 0, 4, ..., 2572
  EXPECT_EQ(ImportAmass(kAmass, At(0.0)).poses.size(), 2575u);
  for (const SmplPose& p : m30.poses) {
    EXPECT_EQ(p.positions[0], p.root_position);
    EXPECT_EQ(p.root_orientation, p.local_rotations[0]);
  }
  // Y up: the pelvis is above the feet.
  EXPECT_GT(m30.poses[0].positions[0].y(), m30.poses[0].positions[msgs::kLeftFoot].y() + 0.7);
}

TEST(AmassTest, RotationsMatchTheClipsSmplFitFrameForFrame) {
  // The 60 fps clip is every second 120 fps AMASS frame from frame 0 (found by matching the body
  // rotations: offset 0 agrees to 6e-8 rad, offsets 1-3 differ by 0.1-0.3 rad), turned to Y up
  // and to face +Z at frame 0.
  const std::vector<SmplPose> imported = ImportAmass(kAmass, At(60.0)).poses;
  const std::vector<SmplPose> fit = testing::BodyModelPoses();
  ASSERT_EQ(fit.size(), 1287u);
  const double error = testing::MaxRotationError(First(imported, fit.size()), fit);
  std::cout << "[measured] AMASS import vs clip_000000_smpl85 rotations (face-z): max " << error
            << " rad\n";
  EXPECT_LT(error, 1e-6);  // the clip's fit is float32
}

TEST(AmassTest, FacingOnlyTurnsTheMotionAndFeaturesDoNotDependOnIt) {
  AmassImportOptions raw = At(30.0);
  raw.face_z = false;
  const AmassMotion turned = ImportAmass(kAmass);
  const AmassMotion unturned = ImportAmass(kAmass, raw);
  EXPECT_NEAR(HeadingAngle(turned.poses[0].local_rotations[0]), 0.0, 1e-12);
  // Without the turn, frame 0 keeps the heading of the pre-face-z fit (clip_000000_smpl85.npy).
  EXPECT_NEAR(HeadingAngle(unturned.poses[0].local_rotations[0]), testing::kSmpl85Frame0Heading,
              1e-5);
  const FeatureMatrix a = EncodeSequence(turned.poses);
  const FeatureMatrix b = EncodeSequence(unturned.poses);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(AmassTest, EncodedImportMatchesTheClip) {
  const FeatureMatrix clip = testing::LoadClip();
  const std::vector<SmplPose> neutral = First(ImportAmass(kAmass, At(60.0)).poses, 1287);
  const std::vector<double> e = GroupErrors(EncodeSequence(neutral), clip, "AMASS 60 fps neutral");
  // Rotations, heading and root path do not depend on the body: float32 rounding of the clip.
  EXPECT_LT(e[0], 1e-5);
  EXPECT_LT(e[1], 1e-5);
  EXPECT_LT(e[4], 1e-5);
  // Joint positions and velocities do: the neutral skeleton is not the clip's body (up to 9 cm
  // per bone; positions are relative to the root and on the floor, which also moves).
  EXPECT_LT(e[2], 0.25);
  EXPECT_LT(e[3], 0.02);

  // With the clip's own body, measured from its first decoded frame, everything matches.
  AmassImportOptions own = At(60.0);
  own.skeleton = MeasureSkeleton(DecodeSequence(clip.topRows(1))[0]);
  const std::vector<SmplPose> measured = First(ImportAmass(kAmass, own).poses, 1287);
  for (double error : GroupErrors(EncodeSequence(measured), clip, "AMASS 60 fps measured body")) {
    EXPECT_LT(error, 1e-5);
  }
}

TEST(AmassTest, At30FpsTheImportMatchesTheClipTakenEverySecondFrame) {
  const FeatureMatrix clip = testing::LoadClip();
  const FeatureMatrix clip30 = EncodeSequence(testing::EveryNth(DecodeSequence(clip), 2));
  AmassImportOptions own;  // 30 fps
  own.skeleton = MeasureSkeleton(DecodeSequence(clip.topRows(1))[0]);
  const std::vector<SmplPose> imported = ImportAmass(kAmass, own).poses;
  ASSERT_EQ(imported.size(), static_cast<size_t>(clip30.rows()));
  for (double error : GroupErrors(EncodeSequence(imported), clip30, "AMASS 30 fps measured body")) {
    EXPECT_LT(error, 1e-5);
  }
}

// --- bad archives ---

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-amass-" + std::to_string(::getpid()) + "-" + name;
}

NpyArray Doubles(std::vector<int64_t> shape, const std::vector<double>& values) {
  NpyArray a;
  a.shape = std::move(shape);
  a.dtype = NpyDtype::kFloat64;
  a.bytes.resize(values.size() * 8);
  if (!values.empty()) std::memcpy(a.bytes.data(), values.data(), a.bytes.size());
  return a;
}

void ExpectAmassError(const std::vector<std::pair<std::string, NpyArray>>& arrays,
                      const std::string& needle, AmassImportOptions options = {}) {
  const std::string path = TempPath("bad.npz");
  WriteNpz(path, arrays);
  try {
    ImportAmass(path, options);
    ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const AmassError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(AmassTest, BadArchivesAreClearErrors) {
  const NpyArray poses = Doubles({3, 156}, std::vector<double>(3 * 156, 0.1));
  const NpyArray trans = Doubles({3, 3}, std::vector<double>(9, 0.0));
  const NpyArray rate = Doubles({}, {120.0});
  // A minimal valid archive imports.
  const std::string ok = TempPath("ok.npz");
  WriteNpz(ok, {{"poses", poses}, {"trans", trans}, {"mocap_framerate", rate}});
  EXPECT_EQ(ImportAmass(ok, At(120.0)).poses.size(), 3u);
  std::remove(ok.c_str());

  ExpectAmassError({{"trans", trans}, {"mocap_framerate", rate}}, "no 'poses' array");
  ExpectAmassError({{"poses", poses}, {"mocap_framerate", rate}}, "no 'trans' array");
  ExpectAmassError({{"poses", poses}, {"trans", trans}}, "no 'mocap_framerate'");
  ExpectAmassError({{"poses", Doubles({3, 30}, std::vector<double>(90, 0.0))},
                    {"trans", trans},
                    {"mocap_framerate", rate}},
                   "expected 'poses' of shape (T >= 1, >= 66), got (3, 30)");
  ExpectAmassError({{"poses", Doubles({0, 156}, {})}, {"trans", trans}, {"mocap_framerate", rate}},
                   "got (0, 156)");
  ExpectAmassError({{"poses", poses},
                    {"trans", Doubles({2, 3}, std::vector<double>(6, 0.0))},
                    {"mocap_framerate", rate}},
                   "expected 'trans' of shape (3, 3) to match 'poses', got (2, 3)");
  ExpectAmassError({{"poses", poses}, {"trans", trans}, {"mocap_framerate", Doubles({}, {0.0})}},
                   "'mocap_framerate' must be one value > 0");
  std::vector<double> with_nan(3 * 156, 0.1);
  with_nan[200] = std::numeric_limits<double>::quiet_NaN();
  ExpectAmassError(
      {{"poses", Doubles({3, 156}, with_nan)}, {"trans", trans}, {"mocap_framerate", rate}},
      "'poses' holds a non-finite value at element 200");
  ExpectAmassError({{"poses", poses}, {"trans", trans}, {"mocap_framerate", rate}},
                   "target_fps must be finite", At(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_THROW(ImportAmass("/nonexistent/a.npz"), NpzError);
}

}  // namespace
}  // namespace kinema::model
