// The few-step samplers (DDIM, DPM-Solver++) against a case with a known answer: data
// x0 ~ N(0, s^2 I), whose exact noise prediction is eps(x_t) = sigma_t x_t / (alpha_t^2 s^2 +
// sigma_t^2), and whose probability-flow ODE carries x_T to x0 = x_T s / sqrt(alpha_T^2 s^2 +
// sigma_T^2). A solver's error must shrink with more steps, and the second-order solver must
// beat DDIM at the same number of steps: what makes it worth offering as a preset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "model/sampling/latent_sampler.h"

namespace kinema::model {
namespace {

constexpr int kLatent = 8;
constexpr double kDataStd = 0.5;

// The exact noise prediction for Gaussian data, at the sampler's respaced steps.
class GaussianDenoiser final : public Denoiser {
 public:
  explicit GaussianDenoiser(const DdpmSchedule& schedule) : schedule_(schedule) {}
  int latent_dim() const override { return kLatent; }
  void SetConditions(const float*, const float*) override {}
  void PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) override {
    const double ab = schedule_.alphas_cumprod[step];
    const double factor = std::sqrt(1.0 - ab) / (ab * kDataStd * kDataStd + (1.0 - ab));
    for (int i = 0; i < kLatent; ++i) {
      eps_cond[i] = static_cast<float>(factor * x[i]);
      if (eps_uncond) eps_uncond[i] = eps_cond[i];
    }
  }

 private:
  const DdpmSchedule& schedule_;
};

// Counts the values drawn.
class CountingNoise final : public NoiseSource {
 public:
  void Normal(float* out, int n) override {
    inner_.Normal(out, n);
    drawn += n;
  }
  int drawn = 0;

 private:
  SeededNoise inner_{7};
};

// The largest |x0 - exact| / |exact| over the latent, sampling with `steps` of 50.
double RelativeError(SamplingMethod method, int steps) {
  const DiffusionSampler sampler(MakeCosineSchedule(50, steps), method);
  GaussianDenoiser denoiser(sampler.schedule());
  SeededNoise noise(3);
  float x_t[kLatent];
  SeededNoise(3).Normal(x_t, kLatent);  // the x_T the sampler will draw
  const float cond[1] = {0.0f};
  float latent[kLatent];
  sampler.Sample(denoiser, cond, nullptr, {1.0f, 1.0f}, noise, latent, nullptr);
  const double ab_t = sampler.schedule().alphas_cumprod.back();
  const double to_x0 = kDataStd / std::sqrt(ab_t * kDataStd * kDataStd + (1.0 - ab_t));
  double worst = 0.0;
  for (int i = 0; i < kLatent; ++i) {
    const double exact = to_x0 * x_t[i];
    worst = std::max(worst, std::abs(latent[i] - exact) / std::abs(exact));
  }
  return worst;
}

TEST(FewStepSamplerTest, SolversConvergeToTheExactOdeSolution) {
  const int steps[] = {5, 10, 20, 50};
  double ddim[4], dpm[4];
  for (int k = 0; k < 4; ++k) {
    ddim[k] = RelativeError(SamplingMethod::kDdim, steps[k]);
    dpm[k] = RelativeError(SamplingMethod::kDpmSolver, steps[k]);
    std::printf("%2d steps: relative error of x0, DDIM %.4f, DPM-Solver++ %.4f\n", steps[k],
                ddim[k], dpm[k]);
    EXPECT_LT(dpm[k], ddim[k]) << "second order beats first order at " << steps[k] << " steps";
  }
  for (int k = 1; k < 4; ++k) EXPECT_LT(ddim[k], ddim[k - 1]) << "DDIM at " << steps[k];
  // (At 5 and 10 steps DPM-Solver++'s error is set by its first, first-order step across the
  // schedule's largest jump in log-SNR; from there on it converges at second order.)
  EXPECT_LT(dpm[2], dpm[1]);
  EXPECT_LT(dpm[3], dpm[2] / 6);
  EXPECT_LT(dpm[2], 0.05);
  EXPECT_LT(dpm[3], 0.005);
}

TEST(FewStepSamplerTest, OdeSamplersDrawOnlyTheStartingNoise) {
  for (SamplingMethod method : {SamplingMethod::kDdim, SamplingMethod::kDpmSolver}) {
    const DiffusionSampler sampler(MakeCosineSchedule(50, 10), method);
    GaussianDenoiser denoiser(sampler.schedule());
    CountingNoise noise;
    const float cond[1] = {0.0f};
    float a[kLatent], b[kLatent];
    sampler.Sample(denoiser, cond, nullptr, {1.0f, 1.0f}, noise, a, nullptr);
    EXPECT_EQ(noise.drawn, kLatent) << SamplingMethodName(method);
    CountingNoise same;
    sampler.Sample(denoiser, cond, nullptr, {1.0f, 0.0f}, same, b, nullptr);
    for (int i = 0; i < kLatent; ++i) EXPECT_EQ(a[i], b[i]) << "temperature has no effect";
  }
  const DiffusionSampler ddpm(MakeCosineSchedule(50, 10));
  GaussianDenoiser denoiser(ddpm.schedule());
  CountingNoise noise;
  const float cond[1] = {0.0f};
  float latent[kLatent];
  ddpm.Sample(denoiser, cond, nullptr, {1.0f, 1.0f}, noise, latent, nullptr);
  EXPECT_EQ(noise.drawn, 11 * kLatent) << "x_T and one draw per step, as the reference";
}

TEST(FewStepSamplerTest, ClipX0BoundsEveryMethodsPrediction) {
  // A denoiser that predicts no noise at all: x0 = x / alpha is huge near t = T.
  class Silent final : public Denoiser {
   public:
    int latent_dim() const override { return kLatent; }
    void SetConditions(const float*, const float*) override {}
    void PredictNoise(int, const float*, float* c, float* u) override {
      for (int i = 0; i < kLatent; ++i) c[i] = 0.0f;
      if (u)
        for (int i = 0; i < kLatent; ++i) u[i] = 0.0f;
    }
  };
  for (SamplingMethod method : {SamplingMethod::kDdim, SamplingMethod::kDpmSolver}) {
    const DiffusionSampler sampler(MakeCosineSchedule(50, 10, 2.0f), method);
    Silent denoiser;
    SeededNoise noise(5);
    const float cond[1] = {0.0f};
    float latent[kLatent];
    sampler.Sample(denoiser, cond, nullptr, {1.0f, 1.0f}, noise, latent, nullptr);
    for (int i = 0; i < kLatent; ++i) {
      EXPECT_LE(std::abs(latent[i]), 2.0f + 1e-5f) << SamplingMethodName(method) << " " << i;
    }
  }
}

TEST(FewStepSamplerTest, MethodNamesRoundTripAndUnknownOnesAreNamed) {
  for (SamplingMethod method :
       {SamplingMethod::kDdpm, SamplingMethod::kDdim, SamplingMethod::kDpmSolver}) {
    EXPECT_EQ(ParseSamplingMethod(SamplingMethodName(method)), method);
  }
  try {
    ParseSamplingMethod("euler");
    ADD_FAILURE() << "accepted 'euler'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'euler'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("dpm-solver++"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace kinema::model
