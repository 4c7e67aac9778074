#include "model/motion/npz.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace kinema::model {
namespace {

const std::string kAmass = std::string(KINEMA_SHARED_DIR) + "/data/amass_sample_smplh.npz";

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-npz-" + std::to_string(::getpid()) + "-" + name;
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::string FromHex(const std::string& hex) {
  std::string out;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

// A deflated archive as np.savez_compressed writes them (Python's zipfile, ZIP_DEFLATED): 'a' is
// float32 (2, 3) = 0..5, 'b' is float64 (40,) = 0.5.
const std::string kDeflated = FromHex(
    "504b0304140000000800af318c5d4fe9002a550000009800000005000000612e6e70799bec17ea1b10c9c850c650"
    "ad9e925a9c5ca46ea5a06e9366a2aea3a09e965f54529498179f5f94920a12774bcc294e058a17672416a402f91a"
    "463a0ac69a3a0ab50a64032e063068b007120e4004c40d40bcc00100504b0304140000000800af318c5dfa0b6ce0"
    "4e000000c001000005000000622e6e70799bec17ea1b10c9c850c650ad9e925a9c5ca46ea5a06e9366a1aea3a09e"
    "965f54529498179f5f94920a12774bcc294e058a17672416a402f91a26063a9a3a0ab50ae4032e063078603f4a93"
    "470300504b01021403140000000800af318c5d4fe9002a550000009800000005000000000000000000000080010000"
    "0000612e6e7079504b01021403140000000800af318c5dfa0b6ce04e000000c00100000500000000000000000000"
    "00800178000000622e6e7079504b0506000000000200020066000000e90000000000");

// A stored archive whose member "x.npy" holds "hello, not an array".
const std::string kNotNpy = FromHex(
    "504b0304140000000000c5318c5da7538559130000001300000005000000782e6e707968656c6c6f2c206e6f742061"
    "6e206172726179504b01021403140000000000c5318c5da75385591300000013000000050000000000000000000000"
    "800100000000782e6e7079504b0506000000000100010033000000360000000000");

template <typename E, typename F>
void ExpectError(F f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << needle << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(NpzTest, ReadsTheRealAmassArchive) {
  const NpzArchive archive = NpzArchive::Open(kAmass);
  const std::vector<std::string> keys = archive.Keys();
  for (const char* key : {"poses", "trans", "betas", "gender", "mocap_framerate", "dmpls"}) {
    EXPECT_TRUE(archive.Contains(key)) << key;
    EXPECT_NE(std::find(keys.begin(), keys.end(), key), keys.end()) << key;
  }
  const NpyArray poses = archive.Read("poses");
  EXPECT_EQ(poses.shape, (std::vector<int64_t>{2575, 156}));
  EXPECT_EQ(poses.dtype, NpyDtype::kFloat64);
  const NpyArray rate = archive.Read("mocap_framerate");
  EXPECT_TRUE(rate.shape.empty());
  EXPECT_EQ(rate.ToDoubles(), std::vector<double>{120.0});
  EXPECT_EQ(archive.Read("betas").shape, std::vector<int64_t>{16});
  // 'gender' is a numpy unicode string ('<U4'), which the .npy reader does not support.
  ExpectError<NpyError>([&] { archive.Read("gender"); }, "'<U4' is not supported");
  // The same archive from memory.
  const NpzArchive copy = NpzArchive::FromBytes(FileBytes(kAmass), "copy");
  EXPECT_EQ(copy.Read("trans").ToDoubles(), archive.Read("trans").ToDoubles());
}

TEST(NpzTest, ReadsDeflatedMembers) {
  const NpzArchive archive = NpzArchive::FromBytes(kDeflated, "deflated.npz");
  EXPECT_EQ(archive.Keys(), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(archive.Read("a").ToFloats(), (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(archive.Read("b").ToDoubles(), std::vector<double>(40, 0.5));
}

TEST(NpzTest, WriteThenReadRoundTrips) {
  const std::string path = TempPath("round.npz");
  NpyArray a;
  a.shape = {2, 2};
  a.dtype = NpyDtype::kFloat64;
  a.bytes.resize(32);
  const double values[4] = {1.5, -2.0, 1e-300, 7.0};
  std::memcpy(a.bytes.data(), values, 32);
  NpyArray scalar;
  scalar.dtype = NpyDtype::kFloat64;
  scalar.bytes.resize(8);
  std::memcpy(scalar.bytes.data(), &values[0], 8);
  WriteNpz(path, {{"poses", a}, {"mocap_framerate", scalar}});
  const NpzArchive archive = NpzArchive::Open(path);
  EXPECT_EQ(archive.Keys(), (std::vector<std::string>{"poses", "mocap_framerate"}));
  EXPECT_EQ(archive.Read("poses").ToDoubles(), std::vector<double>(values, values + 4));
  EXPECT_EQ(archive.Read("mocap_framerate").ToDoubles(), std::vector<double>{1.5});
  ExpectError<NpzError>([&] { WriteNpz(path, {{"x", a}, {"x", a}}); }, "'x' appears twice");
  ExpectError<NpzError>(
      [&] {
        WriteNpz("/nonexistent/dir/x.npz", {{"x", a}});
      },
      "/nonexistent/dir/x.npz");
  std::remove(path.c_str());
}

TEST(NpzTest, BadArchivesAreClearErrors) {
  ExpectError<NpzError>([] { NpzArchive::Open("/nonexistent/file.npz"); }, "/nonexistent/file.npz");
  ExpectError<NpzError>([] { NpzArchive::FromBytes("\x93NUMPY not a zip", "bytes.npz"); },
                        "bytes.npz: cannot open as an .npz (zip) archive");
  ExpectError<NpzError>([] { NpzArchive::FromBytes("", "empty.npz"); }, "empty.npz");
  const std::string empty = TempPath("empty.npz");
  std::ofstream(empty).close();
  ExpectError<NpzError>([&] { NpzArchive::Open(empty); }, "the file is empty");
  std::remove(empty.c_str());
  ExpectError<NpzError>([] { NpzArchive::FromBytes(kDeflated.substr(0, 200), "cut.npz"); },
                        "cut.npz: cannot open");
  const NpzArchive archive = NpzArchive::FromBytes(kDeflated, "deflated.npz");
  ExpectError<NpzError>([&] { archive.Read("poses"); },
                        "no array 'poses' (the archive holds: a, b)");

  // A member whose data was corrupted after the archive was written: libzip's CRC check.
  const std::string path = TempPath("crc.npz");
  NpyArray a;
  a.shape = {64};
  a.dtype = NpyDtype::kFloat64;
  a.bytes.assign(512, 0);
  WriteNpz(path, {{"a", a}});
  std::string bytes = FileBytes(path);
  bytes[200] ^= 0x55;  // inside the stored array data
  ExpectError<NpzError>([&] { NpzArchive::FromBytes(bytes, "crc.npz").Read("a"); },
                        "crc.npz: member 'a.npy'");
  // A member that is not an .npy at all: the .npy parser's error, naming archive and member.
  ExpectError<NpyError>([] { NpzArchive::FromBytes(kNotNpy, "x.npz").Read("x"); },
                        "x.npz:x.npy: not a .npy file");
  std::remove(path.c_str());
}

TEST(NpzTest, ArchivesMove) {
  NpzArchive a = NpzArchive::FromBytes(kDeflated, "deflated.npz");
  NpzArchive b = std::move(a);
  EXPECT_EQ(b.Read("a").element_count(), 6);
  EXPECT_EQ(b.source(), "deflated.npz");
}

}  // namespace
}  // namespace kinema::model
