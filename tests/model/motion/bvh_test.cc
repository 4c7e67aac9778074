#include "model/motion/bvh.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "model/motion/motion_codec.h"
#include "model/motion/rotation.h"
#include "tests/model/clip_data.h"

namespace kinema::model {
namespace {

const std::string kReference = testing::DataPath("clip_000000.bvh");

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-bvh-" + std::to_string(::getpid()) + "-" + name;
}

TEST(BvhTest, ParsesTheReferenceFile) {
  const BvhMotion ref = ReadBvh(kReference);
  ASSERT_EQ(ref.joints.size(), 24u);
  EXPECT_EQ(ref.channel_count, 6 + 23 * 3);
  EXPECT_EQ(ref.frame_count(), 1287);
  EXPECT_NEAR(ref.frame_time, 1.0 / 60.0, 1e-6);
  EXPECT_EQ(ref.joints[0].name, "Pelvis");
  EXPECT_EQ(ref.joints[0].channels.size(), 6u);
  EXPECT_EQ(ref.joints[0].channels[3], BvhChannel::kZrotation);
  EXPECT_EQ(ref.joints[1].name, "Left_hip");
  EXPECT_EQ(ref.joints[ref.FindJoint("Left_palm").value()].parent, *ref.FindJoint("Left_wrist"));
  EXPECT_FALSE(ref.FindJoint("Tail").has_value());
  // By hand from the file's first frame line: the root's position and Z rotation.
  EXPECT_NEAR(ref.Translation(0, 0).y(), 0.776466, 1e-12);
  EXPECT_NEAR(ref.frames(0, 3), -4.051968, 1e-12);
}

TEST(BvhTest, ExportOfTheDecodedClipReproducesTheReference) {
  const BvhMotion ref = ReadBvh(kReference);
  const std::vector<SmplPose> poses = DecodeSequence(testing::LoadClip());
  BvhExportOptions options;
  options.reference_root_position = true;  // the reference tool's root channels
  const std::string path = TempPath("clip.bvh");
  WriteBvh(path, poses, 60.0, options);
  const BvhMotion ours = ReadBvh(path);
  std::remove(path.c_str());

  // Hierarchy: names, parents, channel order, offsets and end sites, joint for joint.
  ASSERT_EQ(ours.joints.size(), ref.joints.size());
  for (size_t j = 0; j < ref.joints.size(); ++j) {
    const BvhJoint& a = ours.joints[j];
    const BvhJoint& b = ref.joints[j];
    EXPECT_EQ(a.name, b.name) << j;
    EXPECT_EQ(a.parent, b.parent) << b.name;
    EXPECT_EQ(a.channels, b.channels) << b.name;
    EXPECT_EQ(a.first_channel, b.first_channel) << b.name;
    EXPECT_LT((a.offset - b.offset).cwiseAbs().maxCoeff(), 1e-9) << b.name;
    ASSERT_EQ(a.end_site.has_value(), b.end_site.has_value()) << b.name;
    if (a.end_site) {
      EXPECT_LT((*a.end_site - *b.end_site).norm(), 1e-9) << b.name;
    }
  }
  ASSERT_EQ(ours.frame_count(), ref.frame_count());
  EXPECT_NEAR(ours.frame_time, ref.frame_time, 1e-9);

  // Motion: the same rotations (compared as matrices, so equivalent Euler triples would pass),
  // and the same root channels.
  double rotation = 0.0, root = 0.0, decoded = 0.0;
  for (int f = 0; f < ref.frame_count(); ++f) {
    root = std::max(root, (ours.Translation(f, 0) - ref.Translation(f, 0)).cwiseAbs().maxCoeff());
    for (size_t j = 0; j < ref.joints.size(); ++j) {
      const int joint = static_cast<int>(j);
      rotation = std::max(rotation, RotationAngleBetween(ours.LocalRotation(f, joint),
                                                         ref.LocalRotation(f, joint)));
      // And the file's angles reproduce the decoded rotations (palms: identity).
      const std::optional<msgs::SmplJoint> smpl = [&]() -> std::optional<msgs::SmplJoint> {
        for (int k = 0; k < kJointCount; ++k) {
          if (BvhJointName(k) == ours.joints[j].name) return static_cast<msgs::SmplJoint>(k);
        }
        return std::nullopt;
      }();
      const Eigen::Matrix3d expected =
          smpl ? poses[f].local_rotations[*smpl] : Eigen::Matrix3d::Identity();
      decoded = std::max(decoded, RotationAngleBetween(ours.LocalRotation(f, joint), expected));
    }
  }
  std::cout << "[measured] BVH vs reference: rotations max " << rotation
            << " rad, root channels max " << root << " m; BVH angles vs decoded rotations max "
            << decoded << " rad\n";
  // Both files print 6 decimals: 5e-7 deg = 9e-9 rad per angle, 5e-7 m per position.
  EXPECT_LT(rotation, 1e-6);
  EXPECT_LT(root, 2e-6);
  EXPECT_LT(decoded, 1e-6);
}

TEST(BvhTest, DefaultRootChannelsArePelvisPositions) {
  const std::vector<SmplPose> poses = DecodeSequence(testing::LoadClip().topRows(3));
  const std::string text = FormatBvh(poses, 30.0);
  EXPECT_EQ(text.find("-0.000000"), std::string::npos);  // the feet's zero angles print as 0
  const BvhMotion ours = ParseBvh(text, "ours");
  EXPECT_NEAR(ours.frame_time, 1.0 / 30.0, 1e-6);
  for (int f = 0; f < 3; ++f) {
    EXPECT_LT((ours.Translation(f, 0) - poses[f].root_position).cwiseAbs().maxCoeff(), 5e-7);
  }
  // A measured skeleton goes into the OFFSETs.
  BvhExportOptions own;
  own.skeleton = MeasureSkeleton(poses[0]);
  const BvhMotion shaped = ParseBvh(FormatBvh(poses, 30.0, own), "shaped");
  const int knee = *shaped.FindJoint("Left_knee");
  EXPECT_LT((shaped.joints[knee].offset - own.skeleton.offsets[msgs::kLeftKnee]).norm(), 1e-6);
}

void ExpectBvhError(const std::string& text, const std::string& needle) {
  try {
    ParseBvh(text, "bad.bvh");
    ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const BvhError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.bvh:"), std::string::npos) << e.what();
  }
}

const char kSmall[] =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Knee\n"
    "  {\n"
    "    OFFSET 0 -1 0\n"
    "    CHANNELS 1 Xrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 -1 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.5\n"
    "1 2 3 90 0 0 45\n"
    "0 0 0 0 90 0 -30\n";

TEST(BvhTest, ParsesAnyChannelOrderAndComposesRotationsInFileOrder) {
  const BvhMotion m = ParseBvh(kSmall, "small.bvh");
  ASSERT_EQ(m.joints.size(), 2u);
  EXPECT_EQ(m.channel_count, 7);
  EXPECT_EQ(m.joints[1].first_channel, 6);
  EXPECT_EQ(m.Translation(0, 0), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(m.Translation(0, 1), Eigen::Vector3d::Zero());
  // Frame 0: Rz(90): x -> y. Frame 1: Rx(90) then Ry(0): y -> z.
  EXPECT_LT((m.LocalRotation(0, 0) * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(),
            1e-15);
  EXPECT_LT((m.LocalRotation(1, 0) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(),
            1e-15);
  EXPECT_NEAR(RotationAngleBetween(m.LocalRotation(1, 1), Eigen::Matrix3d::Identity()),
              30.0 * M_PI / 180.0, 1e-15);
}

TEST(BvhTest, MalformedFilesAreClearErrorsWithLineNumbers) {
  const std::string good = kSmall;
  const auto replace = [&good](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  ExpectBvhError("", "unexpected end of file");
  ExpectBvhError("MOTION\n", "bad.bvh:1: expected 'HIERARCHY', got 'MOTION'");
  ExpectBvhError(replace("Xrotation\n", "Wrotation\n"), "unknown channel 'Wrotation'");
  ExpectBvhError(replace("CHANNELS 1", "CHANNELS 9"), "bad.bvh:9: expected an integer in [0, 6]");
  ExpectBvhError(replace("OFFSET 0 -1 0\n    CHANNELS", "OFFSET 0 x 0\n    CHANNELS"),
                 "expected a finite number for OFFSET, got 'x'");
  ExpectBvhError(replace("Frames: 2", "Frames: 3"), "expected 3 frames x 7 channels = 21 values");
  ExpectBvhError(replace("Frames: 2", "Frames: 99999999"), "found 14");  // no huge allocation
  ExpectBvhError(replace("Frames: 2", "Frames: 1"), "found 14");
  ExpectBvhError(replace("-30\n", "nan\n"), "expected a finite number for a frame, got 'nan'");
  ExpectBvhError(replace("0.5", "0"), "Frame Time must be > 0");
  ExpectBvhError(replace("  }\n}\n", "  }\n"),
                 "bad.bvh:16: expected JOINT, End Site or '}', got 'MOTION'");
  ExpectBvhError(replace("End Site", "End Sight"), "expected 'Site', got 'Sight'");
  ExpectBvhError(replace("JOINT Knee", "BONE Knee"), "expected JOINT, End Site or '}'");
  // Deep nesting is bounded.
  std::string deep = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n";
  for (int i = 0; i < 300; ++i) deep += "JOINT j\n{\nOFFSET 0 0 0\n";
  ExpectBvhError(deep, "nested deeper than 256");
  EXPECT_THROW(ReadBvh("/nonexistent/x.bvh"), BvhError);
}

TEST(BvhTest, ExportRejectsBadInput) {
  EXPECT_THROW(FormatBvh({}, 30.0), BvhError);
  std::vector<SmplPose> poses(2);
  EXPECT_THROW(FormatBvh(poses, 0.0), BvhError);
  EXPECT_THROW(FormatBvh(poses, std::nan("")), BvhError);
  poses[1].root_position.x() = std::nan("");
  EXPECT_THROW(FormatBvh(poses, 30.0), BvhError);
  EXPECT_THROW(WriteBvh("/nonexistent/dir/x.bvh", std::vector<SmplPose>(1), 30.0), BvhError);
}

}  // namespace
}  // namespace kinema::model
