// The batched denoising loop (DiffusionSampler::SampleBatch, every method) against the
// single-latent one (Sample), with a plain C++ denoiser whose arithmetic is the same whether it
// runs one item or several: the two must agree bit for bit, item by item (mixed guidance,
// temperatures, traces), and a NaN in one item's noise must stay in that item.
#include "model/sampling/latent_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "tests/support/poisoned_noise.h"

namespace kinema::model {
namespace {

constexpr int kLatent = 6;
constexpr int kCond = 4;

// eps = sin(x + cond) and cos(x - uncond) (per element, conditions cycled), scaled by the step.
void Predict(int step, const float* x, const float* cond, float* out, bool sine) {
  for (int i = 0; i < kLatent; ++i) {
    const float c = cond[i % kCond];
    out[i] = (sine ? std::sin(x[i] + c) : std::cos(x[i] - c)) * (0.5f + 0.05f * step);
  }
}

class FakeDenoiser final : public Denoiser {
 public:
  int latent_dim() const override { return kLatent; }
  void SetConditions(const float* cond, const float* uncond) override {
    cond_ = cond;
    uncond_ = uncond;
  }
  void PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) override {
    Predict(step, x, cond_, eps_cond, true);
    if (eps_uncond) Predict(step, x, uncond_, eps_uncond, false);
  }

 private:
  const float* cond_ = nullptr;
  const float* uncond_ = nullptr;
};

class FakeBatchDenoiser final : public BatchDenoiser {
 public:
  int latent_dim() const override { return kLatent; }
  void SetConditions(int count, const float* const* cond, const float* const* uncond) override {
    cond_.assign(cond, cond + count);
    uncond_.assign(uncond, uncond + count);
  }
  void PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) override {
    ++calls;
    for (size_t b = 0; b < cond_.size(); ++b) {
      Predict(step, x + b * kLatent, cond_[b], eps_cond + b * kLatent, true);
      if (uncond_[b]) Predict(step, x + b * kLatent, uncond_[b], eps_uncond + b * kLatent, false);
    }
  }
  int calls = 0;

 private:
  std::vector<const float*> cond_, uncond_;
};

struct Case {
  std::vector<float> cond, uncond;  // [kCond]; uncond empty: conditional branch only
  SampleSettings settings;
  uint64_t seed;
  int poison = 0;  // 0: none
};

std::unique_ptr<NoiseSource> Noise(const Case& c) {
  if (c.poison > 0) return std::make_unique<testing::PoisonedNoise>(c.seed, c.poison);
  return std::make_unique<SeededNoise>(c.seed);
}

class SampleBatchTest : public ::testing::TestWithParam<SamplingMethod> {};

TEST_P(SampleBatchTest, SampleBatchEqualsSampleItemByItem) {
  const DiffusionSampler sampler(MakeCosineSchedule(50, 10), GetParam());
  // The NaN goes into a draw the method makes: DDPM draws every step, the others only x_T.
  const int poison = GetParam() == SamplingMethod::kDdpm ? 5 : 1;
  const std::vector<Case> cases = {
      {{0.1f, -0.2f, 0.3f, 0.0f}, {0.0f, 0.0f, 0.0f, 0.0f}, {4.0f, 1.0f}, 11},
      {{0.5f, 0.5f, -0.5f, 0.2f}, {}, {4.0f, 1.0f}, 12},                                // no uncond
      {{-0.3f, 0.1f, 0.0f, 0.4f}, {0.2f, 0.1f, 0.0f, -0.1f}, {1.0f, 0.7f}, 13},         // cfg 1
      {{0.2f, 0.2f, 0.2f, 0.2f}, {0.1f, 0.3f, 0.0f, 0.0f}, {2.5f, 0.0f}, 14},           // no noise
      {{0.0f, 0.3f, -0.1f, 0.1f}, {0.0f, 0.1f, 0.0f, 0.0f}, {4.0f, 1.0f}, 15, poison},  // NaN
  };
  std::vector<std::vector<float>> expected(cases.size(), std::vector<float>(kLatent));
  std::vector<SamplerTrace> expected_traces(cases.size());
  for (size_t i = 0; i < cases.size(); ++i) {
    FakeDenoiser denoiser;
    const std::unique_ptr<NoiseSource> noise = Noise(cases[i]);
    sampler.Sample(denoiser, cases[i].cond.data(),
                   cases[i].uncond.empty() ? nullptr : cases[i].uncond.data(), cases[i].settings,
                   *noise, expected[i].data(), &expected_traces[i]);
  }

  std::vector<std::unique_ptr<NoiseSource>> noises;
  std::vector<std::vector<float>> got(cases.size(), std::vector<float>(kLatent));
  std::vector<SamplerTrace> traces(cases.size());
  std::vector<BatchItem> items;
  for (size_t i = 0; i < cases.size(); ++i) {
    noises.push_back(Noise(cases[i]));
    BatchItem item;
    item.cond = cases[i].cond.data();
    item.uncond = cases[i].uncond.empty() ? nullptr : cases[i].uncond.data();
    item.settings = cases[i].settings;
    item.noise = noises.back().get();
    item.latent = got[i].data();
    item.trace = i % 2 == 0 ? &traces[i] : nullptr;
    items.push_back(item);
  }
  FakeBatchDenoiser denoiser;
  sampler.SampleBatch(denoiser, items);
  EXPECT_EQ(denoiser.calls, 10) << "one denoiser call per step for the whole batch";

  for (size_t i = 0; i + 1 < cases.size(); ++i) {
    EXPECT_EQ(got[i], expected[i]) << "item " << i;
    if (items[i].trace) {
      EXPECT_EQ(traces[i].x, expected_traces[i].x) << "item " << i;
      EXPECT_EQ(traces[i].eps, expected_traces[i].eps) << "item " << i;
      EXPECT_EQ(traces[i].sample, expected_traces[i].sample) << "item " << i;
    }
  }
  // The poisoned item has NaN where it has NaN alone (this denoiser works element by element),
  // the same values elsewhere; the other items are untouched (above).
  ASSERT_TRUE(std::isnan(expected.back()[0]));
  for (int k = 0; k < kLatent; ++k) {
    EXPECT_EQ(std::isnan(got.back()[k]), std::isnan(expected.back()[k])) << k;
    if (!std::isnan(expected.back()[k])) {
      EXPECT_EQ(got.back()[k], expected.back()[k]) << k;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(EveryMethod, SampleBatchTest,
                         ::testing::Values(SamplingMethod::kDdpm, SamplingMethod::kDdim,
                                           SamplingMethod::kDpmSolver),
                         [](const auto& info) {
                           return std::string(info.param == SamplingMethod::kDdpm   ? "Ddpm"
                                              : info.param == SamplingMethod::kDdim ? "Ddim"
                                                                                    : "DpmSolver");
                         });

TEST(LatentSamplerTest, SampleBatchRejectsIncompleteItems) {
  const DiffusionSampler sampler(MakeCosineSchedule(50, 10));
  FakeBatchDenoiser denoiser;
  sampler.SampleBatch(denoiser, {});  // nothing to do
  EXPECT_EQ(denoiser.calls, 0);
  const std::vector<float> cond(kCond, 0.0f);
  std::vector<float> latent(kLatent);
  BatchItem item;
  item.cond = cond.data();
  item.latent = latent.data();  // no noise source
  try {
    sampler.SampleBatch(denoiser, {item});
    ADD_FAILURE() << "an item without a noise source was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("item 0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace kinema::model
