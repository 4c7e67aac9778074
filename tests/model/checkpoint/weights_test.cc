// Reading the published checkpoint format (the parity fixtures' tae.pth / trans.pth), writing
// and re-reading both formats, key checks, and hostile files.
#include "model/checkpoint/weights.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "model/checkpoint/safetensors.h"
#include "model/checkpoint/torch_zip.h"

namespace kinema::model {
namespace {

std::string FixtureDir() {
  const char* env = std::getenv("PARITY_FIXTURES");
  return env && *env ? env : std::string(KINEMA_SHARED_DIR) + "/fixtures/parity_a";
}

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-weights-" + std::to_string(::getpid()) + "-" + name;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// Calls `fn`, which must throw WeightsError whose message contains every needle.
template <typename Fn>
void ExpectWeightsError(Fn fn, const std::vector<std::string>& needles) {
  try {
    fn();
    ADD_FAILURE() << "no error; expected one mentioning '" << needles.front() << "'";
  } catch (const WeightsError& e) {
    for (const std::string& needle : needles) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
          << "'" << needle << "' not in: " << e.what();
    }
  }
}

// The offset of the data of zip entry `name` (from its local file header).
size_t EntryDataOffset(const std::string& zip, const std::string& name) {
  for (size_t pos = zip.find("PK\x03\x04"); pos != std::string::npos;
       pos = zip.find("PK\x03\x04", pos + 4)) {
    const auto u16 = [&](size_t at) {
      return static_cast<size_t>(static_cast<unsigned char>(zip[at])) |
             static_cast<size_t>(static_cast<unsigned char>(zip[at + 1])) << 8;
    };
    const size_t name_length = u16(pos + 26);
    const size_t extra_length = u16(pos + 28);
    if (zip.compare(pos + 30, name_length, name) == 0) return pos + 30 + name_length + extra_length;
  }
  return std::string::npos;
}

TEST(WeightsTest, ReadsThePublishedTaeFormat) {
  const std::string path = FixtureDir() + "/tae.pth";
  EXPECT_EQ(DetectWeightsFormat(path), WeightsFormat::kTorchZip);
  EXPECT_EQ(ListTorchCheckpointEntries(path), std::vector<std::string>{"net"});
  const StateDict net = ReadTorchCheckpoint(path, "net");
  ASSERT_TRUE(net.count("tae.decode_proj.weight"));
  const TensorData& w = net.at("tae.decode_proj.weight");
  EXPECT_EQ(w.dtype(), DType::kFloat32);
  EXPECT_EQ(w.shape()[1], 16);
  for (const auto& [name, tensor] : net) {
    EXPECT_EQ(name.rfind("tae.", 0), 0u) << name;
    for (float v : tensor.ToFloats()) ASSERT_TRUE(std::isfinite(v)) << name;
  }
}

TEST(WeightsTest, ReadsTheTransformerEntryAndSkipsOptimizerState) {
  const std::string path = FixtureDir() + "/trans.pth";
  const std::vector<std::string> entries = ListTorchCheckpointEntries(path);
  EXPECT_EQ(entries, (std::vector<std::string>{"trans", "scheduler", "optimizer"}));
  const StateDict trans = ReadTorchCheckpoint(path, "trans");
  // The learned attention scale is a float64 0-dim tensor at its default log2(78^2 - 78).
  const TensorData& scale = trans.at("transformer.h.0.attn.scale");
  EXPECT_EQ(scale.dtype(), DType::kFloat64);
  EXPECT_TRUE(scale.shape().empty());
  EXPECT_DOUBLE_EQ(scale.ScalarValue(), std::log2(78.0 * 78.0 - 78.0));
  EXPECT_TRUE(trans.count("diff_loss.net.final_layer.linear.bias"));
  EXPECT_TRUE(trans.count("out_proj.weight"));
}

TEST(WeightsTest, MissingEntryListsTheTopLevelKeys) {
  ExpectWeightsError([] { ReadTorchCheckpoint(FixtureDir() + "/trans.pth", "net"); },
                     {"no entry 'net'", "'trans', 'scheduler', 'optimizer'"});
  ExpectWeightsError([] { ReadTorchCheckpoint(FixtureDir() + "/trans.pth", "scheduler"); },
                     {"maps 'base_lrs' to a list, not a tensor"});
}

StateDict SmallDict() {
  StateDict d;
  d.emplace("module.a.weight", TensorData::FromFloats({2, 3}, {1, 2, 3, 4, 5, -6.5f}));
  d.emplace("module.b", TensorData::FromFloats({}, {0.25f}));
  std::vector<uint8_t> f64(8);
  const double third = 1.0 / 3.0;
  std::memcpy(f64.data(), &third, 8);
  d.emplace("scale", TensorData(DType::kFloat64, {}, f64));
  // float16 1.0, -2.0, 65504 (max), 2^-24 (smallest subnormal)
  d.emplace("half",
            TensorData(DType::kFloat16, {4}, {0x00, 0x3c, 0x00, 0xc0, 0xff, 0x7b, 0x01, 0x00}));
  d.emplace("bf16", TensorData(DType::kBFloat16, {1}, {0xc0, 0x3f}));  // 1.5
  return d;
}

void ExpectSame(const StateDict& a, const StateDict& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, t] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    const TensorData& u = b.at(name);
    EXPECT_EQ(t.dtype(), u.dtype()) << name;
    EXPECT_EQ(t.shape(), u.shape()) << name;
    ASSERT_EQ(t.nbytes(), u.nbytes()) << name;
    EXPECT_EQ(std::memcmp(t.data(), u.data(), t.nbytes()), 0) << name;
  }
}

TEST(WeightsTest, TorchZipRoundTripAndModulePrefix) {
  const std::string path = TempPath("roundtrip.pth");
  const StateDict d = SmallDict();
  WriteTorchCheckpoint(path, {{"trans", d}, {"other", {}}});
  EXPECT_EQ(ListTorchCheckpointEntries(path), (std::vector<std::string>{"trans", "other"}));
  const StateDict back = ReadTorchCheckpoint(path, "trans");
  ExpectSame(d, back);
  const StateDict stripped = StripModulePrefix(back, path);
  EXPECT_TRUE(stripped.count("a.weight"));
  EXPECT_TRUE(stripped.count("b"));
  EXPECT_EQ(stripped.at("half").ToFloats(),
            (std::vector<float>{1.0f, -2.0f, 65504.0f, std::ldexp(1.0f, -24)}));
  EXPECT_EQ(stripped.at("bf16").ToFloats(), std::vector<float>{1.5f});
  EXPECT_DOUBLE_EQ(stripped.at("scale").ScalarValue(), 1.0 / 3.0);

  StateDict clash;
  clash.emplace("module.x", TensorData::FromFloats({1}, {1}));
  clash.emplace("x", TensorData::FromFloats({1}, {2}));
  ExpectWeightsError([&] { StripModulePrefix(clash, "clash.pth"); }, {"clash.pth", "collides"});
  std::remove(path.c_str());
}

TEST(WeightsTest, SafetensorsRoundTripAndConversionFromPth) {
  const std::string path = TempPath("roundtrip.safetensors");
  const StateDict d = SmallDict();
  WriteSafetensors(path, d, {{"format", "kinema"}});
  EXPECT_EQ(DetectWeightsFormat(path), WeightsFormat::kSafetensors);
  std::map<std::string, std::string> metadata;
  ExpectSame(d, ReadSafetensors(path, &metadata));
  EXPECT_EQ(metadata.at("format"), "kinema");

  const StateDict trans = ReadTorchCheckpoint(FixtureDir() + "/trans.pth", "trans");
  WriteSafetensors(path, trans);
  const StateDict back = ReadSafetensors(path);
  ExpectSame(trans, back);
  for (const auto& [name, t] : back) {
    EXPECT_EQ(reinterpret_cast<uintptr_t>(t.data()) % DTypeSize(t.dtype()), 0u) << name;
  }
  std::remove(path.c_str());
}

TEST(WeightsTest, CheckWeightsListsEveryProblem) {
  StateDict d;
  d.emplace("a", TensorData::FromFloats({2, 2}, {1, 2, 3, 4}));
  d.emplace("extra", TensorData::FromFloats({1}, {1}));
  d.emplace("c", TensorData::FromFloats({3}, {1, 2, 3}));
  EXPECT_NO_THROW(CheckWeights(d, {{"a", {2, 2}}, {"extra", {1}}, {"c", {3}}}, "ok"));
  ExpectWeightsError(
      [&] {
        CheckWeights(d, {{"a", {2, 2}}, {"b", {5}}, {"c", {4}}}, "model.pth");
      },
      {"model.pth", "missing keys (1)", "b [5]", "unexpected keys (1)", "extra [1]",
       "mis-shaped keys (1)", "c: expected [4], found [3]", "config"});
}

TEST(WeightsTest, TruncatedAndCorruptedCheckpointsAreClearErrors) {
  const std::string original = ReadFile(FixtureDir() + "/tae.pth");
  ASSERT_GT(original.size(), 1000u);
  const std::string path = TempPath("bad.pth");

  for (const size_t keep :
       {size_t{0}, size_t{3}, size_t{100}, original.size() / 2, original.size() - 10}) {
    WriteFile(path, original.substr(0, keep));
    ExpectWeightsError([&] { ReadTorchCheckpoint(path, "net"); }, {path});
  }
  // A flipped byte inside the pickle and inside a tensor's storage: both fail their CRC-32.
  const size_t pickle_at = EntryDataOffset(original, "tae/data.pkl");
  const size_t storage_at = EntryDataOffset(original, "tae/data/0");
  ASSERT_NE(pickle_at, std::string::npos);
  ASSERT_NE(storage_at, std::string::npos);
  for (const size_t at : {pickle_at + 200, storage_at + 17}) {
    std::string bad = original;
    bad[at] = static_cast<char>(bad[at] ^ 0x5a);
    WriteFile(path, bad);
    ExpectWeightsError([&] { ReadTorchCheckpoint(path, "net"); }, {path, "corrupted"});
  }
  WriteFile(path, std::string(4096, 'x'));
  EXPECT_EQ(DetectWeightsFormat(path), WeightsFormat::kUnknown);
  ExpectWeightsError([&] { ReadTorchCheckpoint(path, "net"); }, {"not a readable torch.save zip"});
  const std::string legacy("\x80\x02\x8a\x0a\x6c\xfc\x9c\x46\xf9\x20\x6a\xa8\x50\x19rest", 18);
  WriteFile(path, legacy);
  EXPECT_EQ(DetectWeightsFormat(path), WeightsFormat::kTorchLegacy);
  ExpectWeightsError([&] { ReadTorchCheckpoint(path, "net"); }, {"legacy torch.save format"});
  ExpectWeightsError([] { ReadTorchCheckpoint("/nonexistent/x.pth", "net"); },
                     {"/nonexistent/x.pth"});
  std::remove(path.c_str());
}

TEST(WeightsTest, HostileSafetensorsAreClearErrors) {
  const std::string path = TempPath("bad.safetensors");
  const auto with_header = [](const std::string& json, const std::string& data) {
    std::string out(8, '\0');
    for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((json.size() >> (8 * i)) & 0xff);
    return out + json + data;
  };
  const std::string f32x2(8, '\0');
  WriteFile(path, with_header(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", f32x2));
  EXPECT_EQ(ReadSafetensors(path).at("a").numel(), 2);

  WriteFile(path, "short");
  ExpectWeightsError([&] { ReadSafetensors(path); }, {"too short"});
  std::string huge = with_header("{}", "");
  huge[5] = 0x10;
  WriteFile(path, huge);
  ExpectWeightsError([&] { ReadSafetensors(path); }, {"does not fit"});
  WriteFile(path, with_header("{not json", ""));
  ExpectWeightsError([&] { ReadSafetensors(path); }, {"not valid JSON"});
  WriteFile(path, with_header(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", "1234"));
  ExpectWeightsError([&] { ReadSafetensors(path); }, {"tensor 'a'", "outside"});
  WriteFile(path, with_header(R"({"a":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", f32x2));
  ExpectWeightsError([&] { ReadSafetensors(path); }, {"tensor 'a'", "needs 12 bytes"});
  WriteFile(path, with_header(R"({"a":{"dtype":"C64","shape":[1],"data_offsets":[0,8]}})", f32x2));
  ExpectWeightsError([&] { ReadSafetensors(path); }, {"unsupported dtype 'C64'"});
  WriteFile(path, with_header(R"({"a":{"dtype":"F32","shape":[-1],"data_offsets":[0,8]}})", f32x2));
  ExpectWeightsError([&] { ReadSafetensors(path); }, {"bad shape"});
  WriteFile(path, with_header(R"({"a":[1,2]})", f32x2));
  ExpectWeightsError([&] { ReadSafetensors(path); }, {"malformed header entry"});
  std::remove(path.c_str());
}

}  // namespace
}  // namespace kinema::model
