// Eigen as the IK solver uses it: damped least-squares steps on small dense systems.
#include <gtest/gtest.h>

#include <Eigen/Dense>

namespace {

TEST(EigenSolveTest, TwoByTwoSystemMatchesHandSolution) {
  // 2x + y = 5, x + 3y = 10  =>  x = 1, y = 3.
  Eigen::Matrix2d a;
  a << 2, 1, 1, 3;
  const Eigen::Vector2d x = a.ldlt().solve(Eigen::Vector2d(5, 10));
  EXPECT_NEAR(x(0), 1.0, 1e-14);
  EXPECT_NEAR(x(1), 3.0, 1e-14);
}

TEST(EigenSolveTest, DampedLeastSquaresStepEqualsNormalEquationsForm) {
  // dq = Jᵀ (J Jᵀ + λ²I)⁻¹ e  must equal  (JᵀJ + λ²I)⁻¹ Jᵀ e: two routes, one answer.
  Eigen::MatrixXd jacobian(6, 12);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 12; ++c) jacobian(r, c) = std::cos(0.3 * r + 0.7 * c) + (r == c ? 1 : 0);
  }
  Eigen::VectorXd error(6);
  error << 0.1, -0.2, 0.05, 0.3, 0.0, -0.1;
  const double lambda2 = 0.01;
  const Eigen::MatrixXd task_space =
      jacobian * jacobian.transpose() + lambda2 * Eigen::MatrixXd::Identity(6, 6);
  const Eigen::VectorXd dq_task = jacobian.transpose() * task_space.ldlt().solve(error);
  const Eigen::MatrixXd joint_space =
      jacobian.transpose() * jacobian + lambda2 * Eigen::MatrixXd::Identity(12, 12);
  const Eigen::VectorXd dq_joint = joint_space.ldlt().solve(jacobian.transpose() * error);
  EXPECT_LT((dq_task - dq_joint).norm(), 1e-12);
}

}  // namespace
