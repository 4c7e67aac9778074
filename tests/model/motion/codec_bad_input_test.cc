// Adversarial input to the 272-dim decoder, encoder and normaliser: every bad input is a clear
// CodecError (or, where documented, a tested fallback), and no output is ever NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "model/motion/motion_codec.h"
#include "model/motion/normalizer.h"
#include "tests/model/clip_data.h"

namespace kinema::model {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Runs `f`, expecting a CodecError whose message contains every needle.
template <typename F>
void ExpectCodecError(F f, const std::vector<std::string>& needles) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << needles.front() << "'";
  } catch (const CodecError& e) {
    for (const std::string& needle : needles) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
          << "message: " << e.what() << "\nmissing: " << needle;
    }
  }
}

bool AllFinite(const SmplPose& p) {
  bool ok = p.root_position.allFinite() && p.root_orientation.allFinite();
  for (int j = 0; j < kJointCount; ++j) {
    ok = ok && p.local_rotations[j].allFinite() && p.local_quaternions[j].coeffs().allFinite() &&
         p.positions[j].allFinite() && p.fk_positions[j].allFinite();
  }
  return ok;
}

FeatureMatrix Clip(int frames) { return testing::LoadClip().topRows(frames); }

TEST(CodecBadInputTest, WrongWidthNamesExpectedAndActual) {
  const FeatureMatrix narrow = Clip(5).leftCols(263);
  ExpectCodecError([&] { DecodeSequence(narrow); }, {"expected 272 columns, got 263"});
  StreamingDecoder decoder;
  std::vector<SmplPose> poses;
  ExpectCodecError([&] { decoder.DecodeChunk(narrow, &poses); }, {"272 columns, got 263"});
  SmplPose pose;
  const Eigen::RowVectorXd short_frame = Eigen::RowVectorXd::Zero(100);
  ExpectCodecError([&] { decoder.DecodeFrame(short_frame, &pose); },
                   {"frame 0", "expected 272 feature values, got 100"});
  EXPECT_EQ(decoder.frames_decoded(), 0);
  FeatureMatrix wide = FeatureMatrix::Zero(2, 300);
  ExpectCodecError([&] { DecodeSequence(wide); }, {"got 300"});
}

TEST(CodecBadInputTest, ZeroFramesIsAnErrorForSequencesAndANoOpForAChunk) {
  const FeatureMatrix empty(0, kFeatureDim);
  ExpectCodecError([&] { DecodeSequence(empty); }, {"at least 1 frame, got 0"});
  ExpectCodecError([&] { EncodeSequence({}); }, {"at least 1 frame, got 0"});
  StreamingDecoder decoder;
  std::vector<SmplPose> poses(3);
  decoder.DecodeChunk(empty, &poses);
  EXPECT_TRUE(poses.empty());
  EXPECT_EQ(decoder.frames_decoded(), 0);
}

TEST(CodecBadInputTest, NonFiniteAndAbsurdValuesNameFrameAndChannel) {
  struct Case {
    int channel;
    double value;
    std::vector<std::string> needles;
  };
  const Case cases[] = {
      {0, kNan, {"frame 3, channel 0 (root velocity)", "got nan"}},
      {5, kInf, {"channel 5 (heading change)", "got inf"}},
      {8 + 3 * 4 + 1, -kInf, {"channel 21 (position of joint 4 (left_knee))", "got -inf"}},
      {100, kNan, {"velocity of joint 8 (right_ankle)"}},
      {271, kNan, {"rotation of joint 21 (right_wrist)"}},
      {1, 1e300, {"within +-1000000", "got 1000000000"}},
  };
  for (const Case& c : cases) {
    FeatureMatrix x = Clip(6);
    x(3, c.channel) = c.value;
    ExpectCodecError([&] { DecodeSequence(x); }, c.needles);
  }
}

TEST(CodecBadInputTest, AFailedFrameLeavesTheStreamIntact) {
  const FeatureMatrix clip = Clip(12);
  const std::vector<SmplPose> expected = DecodeSequence(clip);
  StreamingDecoder decoder;
  SmplPose pose;
  for (int i = 0; i < 6; ++i) decoder.DecodeFrame(clip.row(i), &pose);
  Eigen::RowVectorXd bad = clip.row(6);
  bad[150] = kNan;
  const Eigen::Matrix3d heading = decoder.heading();
  const Eigen::Vector2d path = decoder.ground_path();
  EXPECT_THROW(decoder.DecodeFrame(bad, &pose), CodecError);
  bad = clip.row(6);
  bad.segment(kRotationOffset + 6 * 3, 6).setZero();  // degenerate rotation of joint 3
  EXPECT_THROW(decoder.DecodeFrame(bad, &pose), CodecError);
  EXPECT_EQ(decoder.frames_decoded(), 6);
  EXPECT_EQ(decoder.heading(), heading);
  EXPECT_EQ(decoder.ground_path(), path);
  for (int i = 6; i < 12; ++i) {
    decoder.DecodeFrame(clip.row(i), &pose);
    EXPECT_EQ(pose.positions[7], expected[i].positions[7]) << i;
  }
}

TEST(CodecBadInputTest, DegenerateSixDThrowsByDefaultAndIsRepairedOnRequest) {
  FeatureMatrix x = Clip(8);
  // Joint 5: parallel rows; the heading change of frame 4: zero vectors.
  x.block(2, kRotationOffset + 6 * 5, 1, 6) << 0.2, 0.4, 0.1, 0.4, 0.8, 0.2;
  ExpectCodecError([&] { DecodeSequence(x); },
                   {"frame 2", "rotation of joint 5 (right_knee)", "degenerate"});
  FeatureMatrix heading = Clip(8);
  heading.block(4, kHeadingChangeOffset, 1, 6).setZero();
  ExpectCodecError([&] { DecodeSequence(heading); }, {"frame 4", "heading change", "degenerate"});

  DecoderConfig repair;
  repair.on_degenerate_rotation = DegenerateRotationPolicy::kRepair;
  StreamingDecoder decoder(repair);
  std::vector<SmplPose> poses;
  decoder.DecodeChunk(x, &poses);
  EXPECT_EQ(decoder.degenerate_rotations(), 1);
  for (const SmplPose& p : poses) EXPECT_TRUE(AllFinite(p));
  // The fallback of MatrixFrom6d: b1 = the first row normalised, b2 = the axis least aligned
  // with it (z for (0.2, 0.4, 0.1)), orthogonalised.
  const Eigen::Vector3d b1 = Eigen::Vector3d(0.2, 0.4, 0.1).normalized();
  EXPECT_LT((poses[2].local_rotations[5].row(0).transpose() - b1).norm(), 1e-15);
  // All-zero rotations everywhere: identity rotations, never NaN.
  FeatureMatrix zeros = Clip(3);
  zeros.rightCols(kFeatureDim - kRotationOffset).setZero();
  zeros.middleCols(kHeadingChangeOffset, 6).setZero();
  StreamingDecoder zero_decoder(repair);
  zero_decoder.DecodeChunk(zeros, &poses);
  EXPECT_EQ(zero_decoder.degenerate_rotations(), 3 * 23);
  for (const SmplPose& p : poses) {
    EXPECT_TRUE(AllFinite(p));
    EXPECT_EQ(p.local_rotations[9], Eigen::Matrix3d::Identity());
  }
}

TEST(CodecBadInputTest, ExtremeButAllowedValuesStayFinite) {
  // Every value at the bound, for many frames: the sums stay finite (the bound's purpose).
  FeatureMatrix x = FeatureMatrix::Constant(64, kFeatureDim, kMaxAbsFeature);
  DecoderConfig repair;
  repair.on_degenerate_rotation = DegenerateRotationPolicy::kRepair;  // (1e6, 1e6, 1e6) rows
  for (const SmplPose& p : DecodeSequence(x, repair)) EXPECT_TRUE(AllFinite(p));
}

TEST(CodecBadInputTest, EncoderRejectsNonRotationsAndNonFinitePositions) {
  std::vector<SmplPose> poses = DecodeSequence(Clip(4));
  std::vector<SmplPose> scaled = poses;
  scaled[2].local_rotations[6] *= 1.01;
  ExpectCodecError([&] { EncodeSequence(scaled); },
                   {"frame 2, joint 6 (spine2)", "expected a rotation matrix"});
  std::vector<SmplPose> reflected = poses;
  reflected[1].local_rotations[0].row(2) *= -1.0;
  ExpectCodecError([&] { EncodeSequence(reflected); }, {"frame 1, joint 0", "det"});
  std::vector<SmplPose> nan_rotation = poses;
  nan_rotation[3].local_rotations[2](1, 1) = kNan;
  ExpectCodecError([&] { EncodeSequence(nan_rotation); }, {"frame 3, joint 2", "not finite"});
  std::vector<SmplPose> nan_position = poses;
  nan_position[0].positions[11].z() = kInf;
  ExpectCodecError([&] { EncodeSequence(nan_position); },
                   {"frame 0, joint 11", "expected a finite position", "inf)"});
  std::vector<SmplPose> far = poses;
  far[1].positions[3].x() = 2e6;
  ExpectCodecError([&] { EncodeSequence(far); }, {"frame 1, joint 3", "within +-1000000"});
  // One frame is enough.
  const FeatureMatrix one = EncodeSequence({poses[0]});
  EXPECT_EQ(one.rows(), 1);
  EXPECT_TRUE(one.allFinite());
}

TEST(CodecBadInputTest, FeaturesFromNpyRejectsWrongRanksAndIntegers) {
  NpyArray ints;
  ints.shape = {2, 272};
  ints.dtype = NpyDtype::kInt32;
  ints.bytes.resize(2 * 272 * 4);
  ExpectCodecError([&] { FeaturesFromNpy(ints, "ints.npy"); }, {"ints.npy", "<i4"});
  NpyArray cube;
  cube.shape = {2, 2, 68};
  cube.dtype = NpyDtype::kFloat32;
  cube.bytes.resize(2 * 2 * 68 * 4);
  ExpectCodecError([&] { FeaturesFromNpy(cube, "cube.npy"); }, {"2-D", "got 3 dimensions"});
}

}  // namespace
}  // namespace kinema::model
