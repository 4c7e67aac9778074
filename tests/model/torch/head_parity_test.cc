// The diffusion head against the reference (fixture group "c. Diffusion head"): the timestep
// embedding, the noise prediction, and the guided prediction of forward_with_cfg.
#include "tests/model/parity_fixture.h"

namespace kinema::model {
namespace {

using parity::ExpectClose;
using parity::FixtureModel;
using parity::Tensor;

TEST(HeadParityTest, TimestepEmbedding) {
  const FloatArray f = FixtureModel().TimestepFrequencies(parity::Ints("head_t"));
  EXPECT_EQ(f.shape, Tensor("head_tfreq").shape);
  ExpectClose("head_tfreq", f.values, parity::Floats("head_tfreq"), 1e-6);
}

TEST(HeadParityTest, NoisePrediction) {
  const FloatArray eps =
      FixtureModel().HeadForward(Tensor("head_x"), parity::Ints("head_t"), Tensor("head_c"));
  EXPECT_EQ(eps.shape, Tensor("head_out").shape);
  ExpectClose("head_out", eps.values, parity::Floats("head_out"), parity::kComponentTolerance);
}

TEST(HeadParityTest, GuidedNoisePrediction) {
  // The guidance scale of the recorded sampling runs (forward_with_cfg was called with it).
  const float cfg = parity::Manifest().at("runs").begin().value().at("cfg").get<float>();
  const FloatArray eps = FixtureModel().HeadForwardWithCfg(
      Tensor("head_cfg_x"), parity::Ints("head_cfg_t"), Tensor("head_cfg_c"), cfg);
  EXPECT_EQ(eps.shape, Tensor("head_cfg_out").shape);
  ExpectClose("head_cfg_out", eps.values, parity::Floats("head_cfg_out"),
              parity::kComponentTolerance);
}

}  // namespace
}  // namespace kinema::model
