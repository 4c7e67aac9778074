// The causal TAE against the reference (fixture group "a. TAE"): encoder mu and clamped
// logvar, the decoder at three lengths, and the normalisation.
#include "tests/model/parity_fixture.h"

namespace kinema::model {
namespace {

using parity::ExpectClose;
using parity::FixtureModel;
using parity::Tensor;

void ExpectEncoding(const std::string& name) {
  const MotionStreamer::Encoding e = FixtureModel().Encode(Tensor("tae_" + name + "_in", true));
  const FloatArray mu = Tensor("tae_" + name + "_mu", true);
  const FloatArray logvar = Tensor("tae_" + name + "_logvar", true);
  EXPECT_EQ(e.mu.shape, mu.shape);
  EXPECT_EQ(e.logvar.shape, logvar.shape);
  ExpectClose("tae_" + name + "_mu", e.mu.values, mu.values, parity::kComponentTolerance);
  ExpectClose("tae_" + name + "_logvar", e.logvar.values, logvar.values,
              parity::kComponentTolerance);
}

TEST(TaeParityTest, EncoderMuAndLogvarForEveryRecordedInput) {
  // enc64, enc30 (not a multiple of 4 frames) and encclamp (the logvar clamp is active).
  int count = 0;
  for (const std::string& name : parity::ArrayGroups("tae_", "_in")) {
    if (name.rfind("enc", 0) != 0) continue;
    ExpectEncoding(name);
    ++count;
  }
  EXPECT_GE(count, 3);
}

TEST(TaeParityTest, EncoderLogvarClampIsActive) {
  const FloatArray logvar = FixtureModel().Encode(Tensor("tae_encclamp_in", true)).logvar;
  const auto& checks = parity::Manifest().at("checks").at("tae_encclamp_logvar_clamped");
  const ModelConfig& c = FixtureModel().config();
  EXPECT_EQ(std::count(logvar.values.begin(), logvar.values.end(), c.tae.logvar_min),
            checks.at("at_minus30").get<int>());
  EXPECT_EQ(std::count(logvar.values.begin(), logvar.values.end(), c.tae.logvar_max),
            checks.at("at_plus20").get<int>());
}

TEST(TaeParityTest, DecoderAtEveryRecordedLength) {
  std::vector<std::string> inputs;
  for (const std::string& name : parity::ArrayGroups("tae_", "_in")) {
    if (name.rfind("dec", 0) == 0) inputs.push_back(name);
  }
  ASSERT_GE(inputs.size(), 3u);  // dec16, dec7, dec5r
  for (const std::string& name : inputs) {
    const FloatArray frames = FixtureModel().Decode(Tensor("tae_" + name + "_in", true));
    const FloatArray ref = Tensor("tae_" + name + "_out", true);
    EXPECT_EQ(frames.shape, ref.shape) << name;
    ExpectClose("tae_" + name + "_out", frames.values, ref.values, parity::kComponentTolerance);
  }
}

TEST(TaeParityTest, NormalisationMatchesTheDataLoader) {
  const NpyArray raw = parity::Array("tae_enc64_raw_f64");
  const FloatArray frames(raw.shape, raw.ToFloats());
  // The reference normalises the float64 data in float64; our input is the float32 data.
  const FloatArray normalised = FixtureModel().Normalize(frames);
  ExpectClose("tae_enc64_in (Normalize)", normalised.values, Tensor("tae_enc64_in", true).values,
              parity::kComponentTolerance);
}

}  // namespace
}  // namespace kinema::model
