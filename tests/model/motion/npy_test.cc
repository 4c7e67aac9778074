#include "model/motion/npy.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace kinema::model {
namespace {

const std::string kData = std::string(KINEMA_SHARED_DIR) + "/data/";

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-npy-" + std::to_string(::getpid()) + "-" + name;
}

// A header as numpy writes it, around the given dict text, followed by `data`.
std::string Handmade(const std::string& dict, const std::string& data, int major = 1) {
  std::string header = dict + "\n";
  std::string out = "\x93NUMPY";
  out.push_back(static_cast<char>(major));
  out.push_back(0);
  const size_t n = header.size();
  out.push_back(static_cast<char>(n & 0xff));
  out.push_back(static_cast<char>((n >> 8) & 0xff));
  if (major >= 2) out.append(2, '\0');
  return out + header + data;
}

TEST(NpyTest, ReadsTheRealClipNumpyWrote) {
  const NpyArray clip = ReadNpy(kData + "clip_000000_272.npy");
  EXPECT_EQ(clip.dtype, NpyDtype::kFloat64);
  EXPECT_EQ(clip.shape, (std::vector<int64_t>{1287, 272}));
  const std::vector<double> values = clip.ToDoubles();
  ASSERT_EQ(values.size(), 1287u * 272u);
  // Frame 0 holds zero root velocity and the identity heading change (6D rows of I).
  EXPECT_EQ(values[0], 0.0);
  EXPECT_EQ(values[1], 0.0);
  EXPECT_NEAR(values[2], 1.0, 1e-12);
  EXPECT_NEAR(values[6], 1.0, 1e-12);
  // Pelvis height of frame 0 (joint 0's y in the position channels) is about a metre.
  EXPECT_GT(values[9], 0.7);
  EXPECT_LT(values[9], 1.3);
}

TEST(NpyTest, ReadsFloat32AndThreeDimensions) {
  const NpyArray joints = ReadNpy(kData + "clip_000000_joints.npy");
  EXPECT_EQ(joints.dtype, NpyDtype::kFloat32);
  EXPECT_EQ(joints.shape, (std::vector<int64_t>{1287, 55, 3}));
  const NpyArray end = ReadNpy(kData + "reference_end_latent.npy");
  EXPECT_EQ(end.shape, (std::vector<int64_t>{1, 16}));
  for (float v : end.ToFloats()) EXPECT_TRUE(std::isfinite(v));
  const NpyArray stdev = ReadNpy(kData + "humanml3d_272_std.npy");
  EXPECT_EQ(stdev.shape, (std::vector<int64_t>{272}));
  for (double v : stdev.ToDoubles()) EXPECT_GT(v, 0.0);
}

TEST(NpyTest, WriteThenReadRoundTripsBothFloatTypes) {
  const std::string path = TempPath("roundtrip.npy");
  const std::vector<float> f = {1.5f, -2.0f, 3.25f, 0.0f, 1e-20f, 7.0f};
  WriteNpy(path, {2, 3}, f);
  NpyArray back = ReadNpy(path);
  EXPECT_EQ(back.dtype, NpyDtype::kFloat32);
  EXPECT_EQ(back.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(back.ToFloats(), f);

  const std::vector<double> d = {M_PI, -M_E, 1e300};
  WriteNpy(path, {3}, d);
  back = ReadNpy(path);
  EXPECT_EQ(back.dtype, NpyDtype::kFloat64);
  EXPECT_EQ(back.ToDoubles(), d);
  std::remove(path.c_str());
}

TEST(NpyTest, SerializedHeaderIsAlignedLikeNumpys) {
  NpyArray a;
  a.shape = {4};
  a.dtype = NpyDtype::kFloat32;
  a.bytes.resize(16);
  const std::string bytes = SerializeNpy(a);
  EXPECT_EQ((bytes.size() - 16) % 64, 0u);
  EXPECT_EQ(bytes[bytes.size() - 17], '\n');
  EXPECT_NE(bytes.find("'shape': (4,)"), std::string::npos);
}

TEST(NpyTest, WrongElementCountIsRejectedOnWrite) {
  EXPECT_THROW(WriteNpy(TempPath("bad.npy"), {2, 2}, std::vector<float>{1, 2, 3}), NpyError);
}

void ExpectRejected(const std::string& bytes, const std::string& needle) {
  try {
    ParseNpy(bytes, "handmade.npy");
    ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const NpyError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("handmade.npy"), std::string::npos) << e.what();
  }
}

TEST(NpyTest, BadInputsAreClearErrors) {
  const std::string f4x2(8, '\0');
  const std::string good = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }";
  ASSERT_EQ(ParseNpy(Handmade(good, f4x2), "ok").element_count(), 2);
  ASSERT_EQ(ParseNpy(Handmade(good, f4x2, 2), "ok").element_count(), 2);

  ExpectRejected("", "magic");
  ExpectRejected("PK\x03\x04 a zip, not npy", "magic");
  ExpectRejected(Handmade(good, f4x2).substr(0, 9), "truncated");
  ExpectRejected(Handmade(good, f4x2.substr(0, 7)), "does not match shape");
  ExpectRejected(Handmade(good, f4x2 + "x"), "does not match shape");
  ExpectRejected(Handmade("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", f4x2),
                 "'>f4' is not supported");
  ExpectRejected(Handmade("{'descr': '|O', 'fortran_order': False, 'shape': (2,), }", f4x2),
                 "not supported");
  ExpectRejected(Handmade("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", f4x2),
                 "Fortran");
  ExpectRejected(Handmade("{'descr': '<f4', 'shape': (2,), }", f4x2), "lacks");
  ExpectRejected(Handmade("{'descr': '<f4', 'fortran_order': False, 'shape': (2, }", f4x2),
                 "bad .npy header");
  // A shape whose byte count overflows, and one that merely claims far more than is present.
  ExpectRejected(Handmade("{'descr': '<f8', 'fortran_order': False, 'shape': "
                          "(4294967296, 4294967296, 4294967296), }",
                          f4x2),
                 "overflows");
  ExpectRejected(
      Handmade("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,), }", f4x2),
      "does not match shape");
  std::string future = Handmade(good, f4x2);
  future[6] = 9;
  ExpectRejected(future, "version 9.0");
  std::string huge_header = Handmade(good, f4x2, 2);
  huge_header[10] = '\xff';
  huge_header[11] = '\x7f';
  ExpectRejected(huge_header, "implausibly large");
}

TEST(NpyTest, MissingFileNamesThePath) {
  try {
    ReadNpy("/nonexistent/file.npy");
    ADD_FAILURE();
  } catch (const NpyError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/file.npy"), std::string::npos);
  }
}

}  // namespace
}  // namespace kinema::model
