// The DDPM schedule constants and single reverse steps against the reference (fixture groups
// "e. Schedule" and "DDPM single steps").
#include "model/sampling/ddpm.h"
#include "model/sampling/noise.h"
#include "tests/model/parity_fixture.h"

namespace kinema::model {
namespace {

using parity::ExpectClose;

DdpmSchedule FixtureSchedule() {
  const ModelConfig config = parity::ConfigFromManifest();
  return MakeCosineSchedule(config.diffusion.train_steps, config.diffusion.sampling_steps);
}

TEST(DdpmParityTest, ScheduleConstants) {
  const DdpmSchedule s = FixtureSchedule();
  // float64 throughout: only the last bits of libm's cos/sqrt/log may differ.
  constexpr double kTolerance = 1e-12;
  ExpectClose("sched_base_betas", s.base_betas, parity::Doubles("sched_base_betas"), kTolerance);
  ExpectClose("sched_betas", s.betas, parity::Doubles("sched_betas"), kTolerance);
  ExpectClose("sched_alphas_cumprod", s.alphas_cumprod, parity::Doubles("sched_alphas_cumprod"),
              kTolerance);
  ExpectClose("sched_alphas_cumprod_prev", s.alphas_cumprod_prev,
              parity::Doubles("sched_alphas_cumprod_prev"), kTolerance);
  ExpectClose("sched_sqrt_alphas_cumprod", s.sqrt_alphas_cumprod,
              parity::Doubles("sched_sqrt_alphas_cumprod"), kTolerance);
  ExpectClose("sched_sqrt_one_minus_alphas_cumprod", s.sqrt_one_minus_alphas_cumprod,
              parity::Doubles("sched_sqrt_one_minus_alphas_cumprod"), kTolerance);
  ExpectClose("sched_sqrt_recip_alphas_cumprod", s.sqrt_recip_alphas_cumprod,
              parity::Doubles("sched_sqrt_recip_alphas_cumprod"), kTolerance);
  ExpectClose("sched_sqrt_recipm1_alphas_cumprod", s.sqrt_recipm1_alphas_cumprod,
              parity::Doubles("sched_sqrt_recipm1_alphas_cumprod"), kTolerance);
  ExpectClose("sched_posterior_variance", s.posterior_variance,
              parity::Doubles("sched_posterior_variance"), kTolerance);
  ExpectClose("sched_posterior_log_variance_clipped", s.posterior_log_variance_clipped,
              parity::Doubles("sched_posterior_log_variance_clipped"), kTolerance);
  ExpectClose("sched_posterior_mean_coef1", s.posterior_mean_coef1,
              parity::Doubles("sched_posterior_mean_coef1"), kTolerance);
  ExpectClose("sched_posterior_mean_coef2", s.posterior_mean_coef2,
              parity::Doubles("sched_posterior_mean_coef2"), kTolerance);
  EXPECT_EQ(s.timestep_map, parity::Ints("sched_timestep_map"));
}

TEST(DdpmParityTest, SingleSteps) {
  const DdpmSchedule s = FixtureSchedule();
  const std::vector<int64_t> t = parity::Ints("ddpm_t");
  const std::vector<float> temperature = parity::Floats("ddpm_temperature");
  const std::vector<float> x = parity::Floats("ddpm_x");
  const std::vector<float> eps = parity::Floats("ddpm_eps");
  const std::vector<float> noise = parity::Floats("ddpm_noise");
  const size_t per_case = x.size() / t.size();  // rows x latent_dim
  std::vector<float> mean(x.size()), x0(x.size()), variance(x.size()), log_variance(x.size()),
      sample(x.size());
  for (size_t k = 0; k < t.size(); ++k) {
    const DdpmStepCoefficients c = StepCoefficients(s, static_cast<int>(t[k]));
    const size_t at = k * per_case;
    const int n = static_cast<int>(per_case);
    DdpmMean(c, &x[at], &eps[at], n, &mean[at], &x0[at]);
    DdpmAddNoise(c, &mean[at], &noise[at], temperature[k], n, &sample[at]);
    std::fill_n(&variance[at], per_case, c.variance);
    std::fill_n(&log_variance[at], per_case, c.log_variance);
  }
  // Pure float32 arithmetic in the reference's order: only exp() may differ in the last bit.
  constexpr double kTolerance = 1e-6;
  ExpectClose("ddpm_pred_xstart", x0, parity::Floats("ddpm_pred_xstart"), kTolerance);
  ExpectClose("ddpm_mean", mean, parity::Floats("ddpm_mean"), kTolerance);
  ExpectClose("ddpm_variance", variance, parity::Floats("ddpm_variance"), kTolerance);
  ExpectClose("ddpm_log_variance", log_variance, parity::Floats("ddpm_log_variance"), kTolerance);
  ExpectClose("ddpm_sample", sample, parity::Floats("ddpm_sample"), kTolerance);
}

TEST(DdpmScheduleTest, RespacingKeepsEvenlySpacedSteps) {
  const DdpmSchedule full = MakeCosineSchedule(50, 50);
  const DdpmSchedule ten = MakeCosineSchedule(50, 10);
  ASSERT_EQ(ten.steps(), 10);
  EXPECT_EQ(ten.timestep_map.front(), 0);
  EXPECT_EQ(ten.timestep_map.back(), 49);
  // The respaced chain keeps the cumulative products of the kept steps.
  for (int i = 0; i < ten.steps(); ++i) {
    EXPECT_NEAR(ten.alphas_cumprod[i], full.alphas_cumprod[ten.timestep_map[i]], 1e-12);
  }
  EXPECT_THROW(MakeCosineSchedule(50, 51), std::invalid_argument);
  EXPECT_THROW(StepCoefficients(full, 50), std::out_of_range);
}

TEST(DdpmScheduleTest, ClipX0BoundsThePredictedCleanLatentOnly) {
  const DdpmSchedule plain = MakeCosineSchedule(50, 25);
  const DdpmSchedule clipped = MakeCosineSchedule(50, 25, 2.0f);
  const int last = plain.steps() - 1;  // near t = T: x0 = ~1000 (x - eps)
  const float x[3] = {0.5f, -0.3f, 0.01f};
  const float eps[3] = {0.4f, -0.2f, 0.01f};
  float mean_plain[3], x0_plain[3], mean_clipped[3], x0_clipped[3];
  DdpmMean(StepCoefficients(plain, last), x, eps, 3, mean_plain, x0_plain);
  DdpmMean(StepCoefficients(clipped, last), x, eps, 3, mean_clipped, x0_clipped);
  EXPECT_GT(x0_plain[0], 50.0f);  // a 0.1 error in eps, amplified
  EXPECT_EQ(x0_clipped[0], 2.0f);
  EXPECT_EQ(x0_clipped[1], -2.0f);
  EXPECT_EQ(x0_clipped[2], x0_plain[2]);  // inside the bound: unchanged
  EXPECT_EQ(mean_clipped[2], mean_plain[2]);
  EXPECT_LT(std::abs(mean_clipped[0]), std::abs(mean_plain[0]));
  EXPECT_THROW(MakeCosineSchedule(50, 25, -1.0f), std::invalid_argument);
}

TEST(NoiseTest, ReplayFollowsOffsetsAndSeededIsReproducible) {
  ReplayNoise replay({0, 1, 2, 3, 4, 5, 6, 7}, {0, 4, 6});
  float out[2];
  replay.Normal(out, 2);
  EXPECT_EQ(out[1], 1.0f);
  replay.Normal(out, 2);
  EXPECT_EQ(out[0], 4.0f);
  replay.Normal(out, 2);
  EXPECT_EQ(out[1], 7.0f);
  EXPECT_THROW(replay.Normal(out, 2), std::out_of_range);

  SeededNoise a(7), b(7);
  std::vector<float> u(1000), v(1000);
  a.Normal(u.data(), 1000);
  b.Normal(v.data(), 1000);
  EXPECT_EQ(u, v);
  double sum = 0, sum2 = 0;
  for (float f : u) {
    sum += f;
    sum2 += f * f;
  }
  EXPECT_NEAR(sum / 1000, 0.0, 0.1);
  EXPECT_NEAR(sum2 / 1000, 1.0, 0.15);
}

}  // namespace
}  // namespace kinema::model
