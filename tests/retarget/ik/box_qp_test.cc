// BoxQp against an exhaustive oracle: for a small problem every combination of "free / at the
// lower bound / at the upper bound" per variable is solved exactly; the feasible candidate with
// the lowest objective is the global minimum of the (convex) problem.
#include "retarget/ik/box_qp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace kinema::retarget {
namespace {

struct Problem {
  Eigen::MatrixXd H;
  Eigen::VectorXd b, lower, upper;
};

double Objective(const Problem& p, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(p.H * x) - p.b.dot(x);
}

Problem Random(int n, std::mt19937& rng, bool some_unbounded) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.05, 1.5);
  Problem p;
  Eigen::MatrixXd a(n + 2, n);
  for (int r = 0; r < a.rows(); ++r) {
    for (int c = 0; c < n; ++c) a(r, c) = normal(rng);
  }
  p.H = a.transpose() * a + 1e-3 * Eigen::MatrixXd::Identity(n, n);
  p.b.resize(n);
  p.lower.resize(n);
  p.upper.resize(n);
  for (int i = 0; i < n; ++i) {
    p.b[i] = 3.0 * normal(rng);
    p.lower[i] = -uniform(rng);
    p.upper[i] = uniform(rng);
    if (some_unbounded && i % 3 == 0) p.lower[i] = -INFINITY;
    if (some_unbounded && i % 4 == 1) p.upper[i] = INFINITY;
  }
  return p;
}

// The exact minimum by enumerating the 3^n active sets.
Eigen::VectorXd Oracle(const Problem& p) {
  const int n = static_cast<int>(p.b.size());
  int combinations = 1;
  for (int i = 0; i < n; ++i) combinations *= 3;
  Eigen::VectorXd best;
  double best_value = INFINITY;
  for (int code = 0; code < combinations; ++code) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    std::vector<int> free;
    int c = code;
    bool finite = true;
    for (int i = 0; i < n; ++i, c /= 3) {
      const int state = c % 3;
      if (state == 0) {
        free.push_back(i);
      } else {
        x[i] = state == 1 ? p.lower[i] : p.upper[i];
        finite &= std::isfinite(x[i]);
      }
    }
    if (!finite) continue;
    if (!free.empty()) {
      const int f = static_cast<int>(free.size());
      Eigen::MatrixXd hff(f, f);
      Eigen::VectorXd rhs(f);
      for (int r = 0; r < f; ++r) {
        rhs[r] = p.b[free[r]];
        for (int k = 0; k < n; ++k) {
          if (std::find(free.begin(), free.end(), k) == free.end()) {
            rhs[r] -= p.H(free[r], k) * x[k];
          }
        }
        for (int s = 0; s < f; ++s) hff(r, s) = p.H(free[r], free[s]);
      }
      const Eigen::VectorXd xf = hff.ldlt().solve(rhs);
      for (int r = 0; r < f; ++r) x[free[r]] = xf[r];
    }
    bool feasible = true;
    for (int i = 0; i < n; ++i)
      feasible &= x[i] >= p.lower[i] - 1e-12 && x[i] <= p.upper[i] + 1e-12;
    if (!feasible) continue;
    const double value = Objective(p, x);
    if (value < best_value) {
      best_value = value;
      best = x;
    }
  }
  return best;
}

TEST(BoxQpTest, MatchesTheExhaustiveOracleOnRandomProblems) {
  std::mt19937 rng(7);
  int constrained = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 6;
    const Problem p = Random(n, rng, trial % 2 == 1);
    const Eigen::VectorXd expected = Oracle(p);
    BoxQp qp(n);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    const BoxQpResult result = qp.Solve(p.H, p.b, p.lower, p.upper, &x);
    ASSERT_NE(result.status, BoxQpStatus::kNotPositiveDefinite);
    EXPECT_NEAR(result.objective, Objective(p, expected), 1e-9 * (1 + std::abs(result.objective)))
        << "trial " << trial;
    EXPECT_LT((x - expected).lpNorm<Eigen::Infinity>(), 1e-6) << "trial " << trial;
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(x[i], p.lower[i]);  // exactly feasible, not within a tolerance
      EXPECT_LE(x[i], p.upper[i]);
    }
    constrained += result.free_variables < n ? 1 : 0;
  }
  EXPECT_GT(constrained, 100);  // the test exercises active bounds, not only interior minima
}

TEST(BoxQpTest, InteriorMinimumIsTheNewtonStep) {
  Eigen::MatrixXd H(2, 2);
  H << 2, 0.5, 0.5, 1;
  const Eigen::VectorXd b = Eigen::Vector2d(0.1, -0.2);
  const Eigen::VectorXd lower = Eigen::Vector2d::Constant(-10),
                        upper = Eigen::Vector2d::Constant(10);
  BoxQp qp(2);
  Eigen::VectorXd x = Eigen::Vector2d(5, 5);  // any feasible start
  const BoxQpResult result = qp.Solve(H, b, lower, upper, &x);
  EXPECT_LT((x - H.ldlt().solve(b)).norm(), 1e-12);
  EXPECT_EQ(result.free_variables, 2);
}

TEST(BoxQpTest, ABoundStopsOneVariableAndTheOtherCompensates) {
  // Unconstrained minimum (1, 1) with strong coupling; x0 <= 0.5 forces x1 to move.
  Eigen::MatrixXd H(2, 2);
  H << 2, 1, 1, 2;
  const Eigen::VectorXd b = H * Eigen::Vector2d(1, 1);
  const Eigen::VectorXd lower = Eigen::Vector2d::Constant(-INFINITY);
  const Eigen::VectorXd upper = Eigen::Vector2d(0.5, INFINITY);
  BoxQp qp(2);
  Eigen::VectorXd x = Eigen::Vector2d::Zero();
  qp.Solve(H, b, lower, upper, &x);
  EXPECT_DOUBLE_EQ(x[0], 0.5);
  EXPECT_NEAR(x[1], (b[1] - H(1, 0) * 0.5) / H(1, 1), 1e-12);  // = 1.25
  // Clamping the unconstrained solution instead would leave x1 at 1: worse.
  const Eigen::VectorXd clamped = Eigen::Vector2d(0.5, 1.0);
  EXPECT_LT(0.5 * x.dot(H * x) - b.dot(x), 0.5 * clamped.dot(H * clamped) - b.dot(clamped));
}

TEST(BoxQpTest, WrongSizesAndInvertedBoundsAreClearErrors) {
  BoxQp qp(3);
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(3, 3);
  Eigen::VectorXd v3 = Eigen::VectorXd::Zero(3), v2 = Eigen::VectorXd::Zero(2);
  Eigen::VectorXd x = v3;
  try {
    qp.Solve(H, v2, v3, v3, &x);
    FAIL() << "accepted a wrong size";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected H [3, 3]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("b 2"), std::string::npos) << e.what();
  }
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(3, 1.0), upper = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(qp.Solve(H, v3, lower, upper, &x), std::invalid_argument);
}

TEST(BoxQpTest, IndefiniteFreeBlockReturnsTheFeasibleStart) {
  Eigen::MatrixXd H(2, 2);
  H << 1, 0, 0, -1;
  BoxQp qp(2);
  Eigen::VectorXd x = Eigen::Vector2d(0.2, -0.3);
  const BoxQpResult result =
      qp.Solve(H, Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1), &x);
  EXPECT_EQ(result.status, BoxQpStatus::kNotPositiveDefinite);
  EXPECT_EQ(x, Eigen::Vector2d(0.2, -0.3));  // the feasible start, untouched
}

}  // namespace
}  // namespace kinema::retarget
