#include "model/motion/motion_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "model/motion/rotation.h"
#include "tests/model/clip_data.h"

namespace kinema::model {
namespace {

using testing::BodyModelPoses;
using testing::Compare;
using testing::EveryNth;
using testing::LoadClip;
using testing::RouteA;
using testing::RouteB;

// Largest |a - b| over the channels [begin, end) of every frame.
double MaxChannelError(const FeatureMatrix& a, const FeatureMatrix& b, int begin, int end) {
  return (a.middleCols(begin, end - begin) - b.middleCols(begin, end - begin))
      .cwiseAbs()
      .maxCoeff();
}

// The channel groups of the layout, for per-group error reports.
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

void ExpectFeaturesNear(const FeatureMatrix& actual, const FeatureMatrix& expected,
                        double tolerance, const std::string& what) {
  ASSERT_EQ(actual.rows(), expected.rows()) << what;
  ASSERT_EQ(actual.cols(), expected.cols()) << what;
  for (const Group& g : kGroups) {
    const double error = MaxChannelError(actual, expected, g.begin, g.end);
    std::cout << "[measured] " << what << ": " << g.name << " max |error| = " << error << "\n";
    EXPECT_LE(error, tolerance) << what << ": " << g.name;
  }
}

double PathLength(const std::vector<SmplPose>& poses) {
  double length = 0.0;
  for (size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Vector3d d = poses[i].root_position - poses[i - 1].root_position;
    length += std::hypot(d.x(), d.z());
  }
  return length;
}

TEST(MotionCodecTest, RouteAAndRouteBAgreeOnTheRealClipAt30Fps) {
  const FeatureMatrix clip = LoadClip();
  ASSERT_EQ(clip.rows(), 1287);
  // 60 fps -> 30 fps: decode every frame (velocities are per 60 fps frame), keep every second.
  const std::vector<SmplPose> neutral = EveryNth(DecodeSequence(clip), 2);
  ASSERT_EQ(neutral.size(), 644u);
  const testing::PositionError e = Compare(RouteA(neutral), RouteB(neutral));
  std::cout << "[measured] route A vs route B, neutral skeleton: max " << e.max << " m, mean "
            << e.mean << " m\n";
  // The clip's body (betas[0] = 1.69: a tall body) has bones up to 9 cm longer than the neutral
  // skeleton's; the differences add up along each chain, so the error is largest at the wrists,
  // head and feet. Measured: max 0.139 m, mean 0.048 m. The bounds allow for that shape
  // difference and nothing else (a wrong rotation or heading convention gives errors of metres).
  EXPECT_LT(e.max, 0.16);
  EXPECT_LT(e.mean, 0.06);
  EXPECT_GT(e.mean, 0.005);  // the neutral skeleton is not the clip's body

  DecoderConfig measured;
  measured.measure_skeleton = true;
  const std::vector<SmplPose> own = EveryNth(DecodeSequence(clip, measured), 2);
  const testing::PositionError m = Compare(RouteA(own), RouteB(own));
  std::cout << "[measured] route A vs route B, skeleton measured from frame 0: max " << m.max
            << " m, mean " << m.mean << " m\n";
  // Positions are float32 in the source data (~1e-7 m at 1 m), the rotations too (~1e-7 rad over
  // chains of up to 7 bones of < 0.5 m): what remains is float32 rounding.
  EXPECT_LT(m.max, 2e-5);
}

TEST(MotionCodecTest, RouteAReproducesTheBodyModelJointsAndRouteBTooWithTheirSkeleton) {
  const std::vector<SmplPose> decoded = [] {
    DecoderConfig config;
    config.measure_skeleton = true;
    return DecodeSequence(LoadClip(), config);
  }();
  const std::vector<SmplPose> body = BodyModelPoses();
  ASSERT_EQ(decoded.size(), body.size());
  // The 272 encoding moved frame 0's root to the x/z origin and the lowest joint to y = 0.
  double floor = body[0].positions[0].y();
  for (const SmplPose& p : body) {
    for (const Eigen::Vector3d& q : p.positions) floor = std::min(floor, q.y());
  }
  const Eigen::Vector3d origin(body[0].positions[0].x(), floor, body[0].positions[0].z());
  std::vector<JointPositions> oracle;
  for (const SmplPose& p : body) {
    JointPositions shifted = p.positions;
    for (Eigen::Vector3d& q : shifted) q -= origin;
    oracle.push_back(shifted);
  }
  const testing::PositionError a = Compare(RouteA(decoded), oracle);
  const testing::PositionError b = Compare(RouteB(decoded), oracle);
  std::cout << "[measured] route A vs body-model joints: max " << a.max << " m; route B "
            << "(measured skeleton) vs body-model joints: max " << b.max << " m\n";
  EXPECT_LT(a.max, 1e-5);
  EXPECT_LT(b.max, 2e-5);
}

TEST(MotionCodecTest, TheClipsBodyIsRigidAndDiffersFromTheNeutralOne) {
  const std::vector<SmplPose> decoded = DecodeSequence(LoadClip());
  const Skeleton first = MeasureSkeleton(decoded[0]);
  double spread = 0.0;
  for (const SmplPose& pose : decoded) {
    const Skeleton s = MeasureSkeleton(pose);
    for (int j = 1; j < kJointCount; ++j) {
      spread = std::max(spread, (s.offsets[j] - first.offsets[j]).norm());
    }
  }
  const Skeleton neutral = NeutralSkeleton();
  double longest_difference = 0.0;
  for (int j = 1; j < kJointCount; ++j) {
    longest_difference =
        std::max(longest_difference, std::abs(first.offsets[j].norm() - neutral.offsets[j].norm()));
  }
  std::cout << "[measured] measured offsets vary by at most " << spread
            << " m over the clip; bone lengths differ from neutral by up to " << longest_difference
            << " m\n";
  EXPECT_LT(spread, 2e-5);
  EXPECT_GT(longest_difference, 0.01);  // "a few cm", as the spec says (measured: 0.089 m)
  EXPECT_LT(longest_difference, 0.12);
}

TEST(MotionCodecTest, RootPathOfTheClipIsAboutTwelveMetres) {
  const std::vector<SmplPose> decoded = DecodeSequence(LoadClip());
  const double length60 = PathLength(decoded);
  const double length30 = PathLength(EveryNth(decoded, 2));
  const Eigen::Vector3d net = decoded.back().root_position - decoded.front().root_position;
  std::cout << "[measured] root ground path: " << length60 << " m at 60 fps, " << length30
            << " m at 30 fps; net displacement " << std::hypot(net.x(), net.z()) << " m\n";
  // data/README.md: about 12 m in total, 1.4 m net, 0.0093 m per 60 fps frame on average.
  EXPECT_NEAR(length60, 12.0, 0.5);
  EXPECT_NEAR(length60 / 1286.0, 0.0093, 0.0003);
  EXPECT_NEAR(length30, 12.0, 0.8);  // chords of 2 frames: slightly shorter
  EXPECT_LE(length30, length60);
  EXPECT_NEAR(std::hypot(net.x(), net.z()), 1.4, 0.2);
  EXPECT_NEAR(decoded[0].root_position.y(), 1.0, 0.05);
  EXPECT_EQ(decoded[0].root_position.x(), 0.0);
  EXPECT_EQ(decoded[0].root_position.z(), 0.0);
}

bool SamePose(const SmplPose& a, const SmplPose& b) {
  bool same = a.root_position == b.root_position && a.root_orientation == b.root_orientation;
  for (int j = 0; j < kJointCount; ++j) {
    same = same && a.local_rotations[j] == b.local_rotations[j] &&
           a.local_quaternions[j].coeffs() == b.local_quaternions[j].coeffs() &&
           a.positions[j] == b.positions[j] && a.fk_positions[j] == b.fk_positions[j];
  }
  return same;
}

TEST(MotionCodecTest, DecodingInChunksGivesExactlyTheWholeSequenceResult) {
  const FeatureMatrix clip = LoadClip();
  DecoderConfig config;
  config.measure_skeleton = true;
  const std::vector<SmplPose> whole = DecodeSequence(clip, config);
  for (const int chunk : {4, 1, 7}) {
    StreamingDecoder decoder(config);
    std::vector<SmplPose> poses;
    size_t checked = 0;
    for (Eigen::Index start = 0; start < clip.rows(); start += chunk) {
      const Eigen::Index n = std::min<Eigen::Index>(chunk, clip.rows() - start);
      decoder.DecodeChunk(clip.middleRows(start, n), &poses);
      ASSERT_EQ(poses.size(), static_cast<size_t>(n));
      for (const SmplPose& pose : poses) {
        ASSERT_TRUE(SamePose(pose, whole[checked])) << "chunk " << chunk << ", frame " << checked;
        ++checked;
      }
    }
    EXPECT_EQ(checked, whole.size());
    EXPECT_EQ(decoder.frames_decoded(), clip.rows());
  }
}

TEST(MotionCodecTest, ResetStartsANewSequence) {
  const FeatureMatrix clip = LoadClip().topRows(40);
  StreamingDecoder decoder;
  std::vector<SmplPose> first, second;
  decoder.DecodeChunk(clip, &first);
  EXPECT_NE(decoder.ground_path(), Eigen::Vector2d::Zero());
  decoder.Reset();
  EXPECT_EQ(decoder.frames_decoded(), 0);
  EXPECT_EQ(decoder.heading(), Eigen::Matrix3d::Identity());
  decoder.DecodeChunk(clip, &second);
  for (size_t i = 0; i < first.size(); ++i) EXPECT_TRUE(SamePose(first[i], second[i])) << i;
}

TEST(MotionCodecTest, EncodeOfDecodeReproducesTheClip) {
  const FeatureMatrix clip = LoadClip();
  ExpectFeaturesNear(EncodeSequence(DecodeSequence(clip)), clip, 1e-5, "encode(decode(clip))");
}

TEST(MotionCodecTest, At30FpsEncodeAndDecodeAreInversesToo) {
  // The proper 30 fps version of the clip: decoded, every second frame, re-encoded.
  const FeatureMatrix clip30 = EncodeSequence(EveryNth(DecodeSequence(LoadClip()), 2));
  ASSERT_EQ(clip30.rows(), 644);
  ExpectFeaturesNear(EncodeSequence(DecodeSequence(clip30)), clip30, 1e-9, "30 fps round trip");
  // Dropping every second 60 fps feature row instead would halve every per-frame velocity.
  FeatureMatrix dropped(644, kFeatureDim);
  for (int i = 0; i < 644; ++i) dropped.row(i) = LoadClip().row(2 * i);
  EXPECT_GT(MaxChannelError(dropped, clip30, 0, 2), 0.005);
}

TEST(MotionCodecTest, EncoderMatchesTheReferenceEncodingOfTheBodyModelData) {
  // The clip was made by the reference encoder from these rotations and joints (60 fps).
  ExpectFeaturesNear(EncodeSequence(BodyModelPoses()), LoadClip(), 1e-5, "encode(smpl85 + joints)");
}

TEST(MotionCodecTest, FeaturesIgnoreWhereTheMotionStartsAndFacesAndDecodingUndoesThat) {
  // The clip's first 200 frames, turned by 40 degrees about Y and moved: same features (the
  // encoding is heading- and origin-free); decoding gives back the motion facing +Z with frame
  // 0's root at the x/z origin and its own lowest joint on the floor.
  const std::vector<SmplPose> original = DecodeSequence(LoadClip().topRows(200));
  const Eigen::Matrix3d turn = RotationY(0.7);
  const Eigen::Vector3d shift(3.0, 0.25, -2.0);
  std::vector<SmplPose> moved = original;
  double floor = original[0].positions[0].y();
  for (SmplPose& pose : moved) {
    pose.local_rotations[0] = turn * pose.local_rotations[0];
    for (Eigen::Vector3d& p : pose.positions) {
      floor = std::min(floor, p.y());
      p = turn * p + shift;
    }
  }
  const FeatureMatrix a = EncodeSequence(original);
  const FeatureMatrix b = EncodeSequence(moved);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
  std::vector<JointPositions> expected = RouteA(original);
  for (JointPositions& frame : expected) {
    for (Eigen::Vector3d& p : frame) p.y() -= floor;
  }
  const std::vector<SmplPose> back = DecodeSequence(b);
  EXPECT_LT(Compare(RouteA(back), expected).max, 1e-12);
  EXPECT_LT(testing::MaxRotationError(back, original), 1e-12);
}

TEST(MotionCodecTest, TheMirroredClipDecodesToTheMirrorOfTheOriginal) {
  const std::vector<SmplPose> original = DecodeSequence(LoadClip());
  const std::vector<SmplPose> mirrored = DecodeSequence(LoadClip("clip_M000000_272.npy"));
  ASSERT_EQ(original.size(), mirrored.size());
  std::vector<SmplPose> expected;
  for (const SmplPose& pose : original) expected.push_back(MirrorPose(pose));
  const double rotation = testing::MaxRotationError(mirrored, expected);
  // The data set put each clip's own lowest joint on the floor, and the body model is not
  // left/right symmetric (e.g. its hips sit at x = +0.0695 and -0.0677), so the two clips' floors
  // differ by a constant: compare heights up to that constant.
  const double floor_shift = mirrored[0].root_position.y() - expected[0].root_position.y();
  double ground = 0.0, height = 0.0, relative = 0.0;
  for (size_t i = 0; i < original.size(); ++i) {
    const Eigen::Vector3d d = mirrored[i].root_position - expected[i].root_position;
    ground = std::max(ground, std::hypot(d.x(), d.z()));
    height = std::max(height, std::abs(d.y() - floor_shift));
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector3d a = mirrored[i].positions[j] - mirrored[i].root_position;
      const Eigen::Vector3d b = expected[i].positions[j] - expected[i].root_position;
      relative = std::max(relative, (a - b).norm());
    }
  }
  // The joints relative to the root differ by the body's own asymmetry: the data set posed the
  // same (asymmetric) body with the mirrored rotations. Forward kinematics of the mirrored
  // rotations with the clip's measured skeleton gives the mirrored clip's joints exactly.
  const Skeleton body = MeasureSkeleton(original[0]);
  double asymmetry = 0.0, posed = 0.0;
  for (int j = 1; j < kJointCount; ++j) {
    const Eigen::Vector3d mirrored_offset =
        Eigen::Vector3d(-1.0, 1.0, 1.0).cwiseProduct(body.offsets[msgs::kSmplMirror[j]]);
    asymmetry = std::max(asymmetry, (body.offsets[j] - mirrored_offset).norm());
  }
  for (size_t i = 0; i < original.size(); ++i) {
    JointPositions fk;
    ForwardKinematics(body, mirrored[i].root_position, expected[i].local_rotations, &fk);
    for (int j = 0; j < kJointCount; ++j) {
      posed = std::max(posed, (fk[j] - mirrored[i].positions[j]).norm());
    }
  }
  std::cout << "[measured] mirror: rotations max " << rotation << " rad, root ground path max "
            << ground << " m, root height max " << height << " m after the floor shift of "
            << floor_shift << " m; joints relative to the root max " << relative
            << " m, which is the body's asymmetry (offsets differ from their mirror images by up "
               "to "
            << asymmetry << " m): FK of the mirrored rotations with the clip's body matches the "
            << "mirrored clip to " << posed << " m\n";
  // Rotations, heading and root path mirror exactly (the M clip's channels are sign flips of
  // this one's, up to float32 rounding).
  EXPECT_LT(rotation, 1e-6);
  EXPECT_LT(ground, 1e-6);
  EXPECT_LT(height, 1e-5);
  EXPECT_LT(relative, 0.06);
  EXPECT_GT(asymmetry, 0.005);
  EXPECT_LT(posed, 2e-5);
}

}  // namespace
}  // namespace kinema::model
