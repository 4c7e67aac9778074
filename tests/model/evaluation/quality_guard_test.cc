// The quality guard: the Frechet distance on known cases, and a small run on the shipped
// default model guarding the exact mode against itself, which must come out as no loss at all
// (the same successes, zero deviation, the distance of the floor) and so pass.
#include "model/evaluation/quality_guard.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace kinema::model {
namespace {

std::vector<std::vector<double>> Gaussian(int n, int dims, double mean, double scale,
                                          uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::vector<double>> rows(n, std::vector<double>(dims));
  for (auto& row : rows) {
    for (double& v : row) v = mean + scale * normal(rng);
  }
  return rows;
}

TEST(QualityGuardTest, FrechetDistanceOfKnownCases) {
  const auto a = Gaussian(400, 3, 0.0, 1.0, 1);
  EXPECT_NEAR(FrechetDistance(a, a), 0.0, 1e-9);
  auto shifted = a;
  for (auto& row : shifted) {
    row[0] += 2.0;
    row[2] -= 1.0;
  }
  EXPECT_NEAR(FrechetDistance(a, shifted), 5.0, 1e-9) << "a pure mean shift: |delta|^2";
  auto scaled = a;
  for (auto& row : scaled) {
    for (double& v : row) v *= 3.0;
  }
  // Means m and 3 m, covariances S and 9 S: |2 m|^2 + tr(S + 9 S - 2 * 3 S) = 4 |m|^2 + 4 tr(S).
  double expected = 0.0;
  for (int d = 0; d < 3; ++d) {
    double mean = 0.0, squares = 0.0;
    for (const auto& row : a) mean += row[d] / a.size();
    for (const auto& row : a) squares += (row[d] - mean) * (row[d] - mean);
    expected += 4.0 * mean * mean + 4.0 * squares / (a.size() - 1);
  }
  EXPECT_NEAR(FrechetDistance(a, scaled), expected, 1e-9 * expected);
  EXPECT_THROW(FrechetDistance(a, {{1.0, 2.0, 3.0}}), std::invalid_argument);
}

TEST(QualityGuardTest, TheExactModeGuardedAgainstItselfLosesNothing) {
  const std::string model = std::string(KINEMA_SOURCE_DIR) + "/assets/models/default/model.yaml";
  QualityGuardOptions options;
  options.presets = {"exact"};
  options.captions_per_family = 1;
  options.seeds_per_caption = 2;
  options.max_latents = 6;
  options.deviation_prompts = 3;
  options.deviation_positions = 2;
  options.speed_latents = 3;
  const QualityGuardReport report = RunQualityGuard(LoadModelBundle(model), model, options);
  ASSERT_EQ(report.presets.size(), 1u);
  const PresetQuality& q = report.presets.front();
  EXPECT_EQ(report.generations, 12);
  EXPECT_DOUBLE_EQ(q.success_rate, report.exact_success_rate);
  EXPECT_EQ(q.deviation, 0.0) << "same context, same seed, same sampler: the same latent";
  EXPECT_GT(report.exact_spread, 0.0) << "other seeds give other latents";
  // FD(exact, other seeds) both ways round: equal up to the rounding of the matrix roots.
  EXPECT_NEAR(q.frechet_distance, report.exact_frechet_floor, 1e-6 * report.exact_frechet_floor);
  EXPECT_TRUE(q.passes) << q.verdict;
  EXPECT_GT(q.ms_per_latent, 0.0);
  const std::string md = QualityGuardMarkdown(report);
  EXPECT_NE(md.find("| exact ("), std::string::npos) << md;
  EXPECT_NE(QualityGuardJson(report).find("\"passes\": true"), std::string::npos);
}

}  // namespace
}  // namespace kinema::model
