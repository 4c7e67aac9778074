// The AR transformer against the reference (fixture group "b. AR transformer"): conditions for
// every recorded prefix length with the prompt and the empty text, the batch-of-2 forward and
// the RoPE table. The prefix lengths come from the manifest (ar_cond_k<k>_all).
#include "tests/model/parity_fixture.h"

namespace kinema::model {
namespace {

using parity::ExpectClose;
using parity::FixtureModel;
using parity::Tensor;

std::vector<int> PrefixLengths() {
  std::vector<int> lengths;
  for (const std::string& k : parity::ArrayGroups("ar_cond_k", "_all"))
    lengths.push_back(std::stoi(k));
  std::sort(lengths.begin(), lengths.end());
  return lengths;
}

TEST(TransformerParityTest, ConditionsForEveryPrefix) {
  const std::vector<int> lengths = PrefixLengths();
  ASSERT_FALSE(lengths.empty());
  const FloatArray prefix = Tensor("ar_prefix");  // [1, K, latent]
  const int64_t latent = prefix.dim(2);
  const int64_t d = FixtureModel().config().transformer.embed_dim;
  for (const int k : lengths) {
    const FloatArray latents({1, k, latent}, parity::Rows(prefix.values, latent, 0, k));
    for (const std::string branch : {"cond", "uncond"}) {
      const std::vector<float> feature =
          parity::Floats(branch == "cond" ? "ar_text_feat" : "ar_empty_feat");
      const FloatArray text({1, static_cast<int64_t>(feature.size())}, feature);
      const FloatArray out = FixtureModel().TransformerForward(text, latents);
      const std::string name = "ar_" + branch + "_k" + std::to_string(k);
      EXPECT_EQ(out.shape, Tensor(name + "_all").shape) << name;
      ExpectClose(name + "_all", out.values, parity::Floats(name + "_all"),
                  parity::kComponentTolerance);
      ExpectClose(name + "_last", parity::Rows(out.values, d, k, k + 1),
                  parity::Floats(name + "_last"), parity::kComponentTolerance);
    }
  }
}

TEST(TransformerParityTest, BatchOfTwo) {
  const FloatArray out =
      FixtureModel().TransformerForward(Tensor("ar_batch2_feat"), Tensor("ar_batch2_prefix"));
  EXPECT_EQ(out.shape, Tensor("ar_batch2_out").shape);
  ExpectClose("ar_batch2_out", out.values, parity::Floats("ar_batch2_out"),
              parity::kComponentTolerance);
}

TEST(TransformerParityTest, RopeTable) {
  const FloatArray rope = FixtureModel().RopeTable();
  EXPECT_EQ(rope.shape, Tensor("ar_rope_cache").shape);
  // Built with the same float32 operations: bit-identical in practice.
  ExpectClose("ar_rope_cache", rope.values, parity::Floats("ar_rope_cache"), 1e-7);
}

}  // namespace
}  // namespace kinema::model
