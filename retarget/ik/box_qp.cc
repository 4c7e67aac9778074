#include "retarget/ik/box_qp.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace kinema::retarget {
namespace {

void Project(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, Eigen::VectorXd* x) {
  for (Eigen::Index i = 0; i < x->size(); ++i) {
    (*x)[i] = std::min(std::max((*x)[i], lower[i]), upper[i]);
  }
}

std::string Shape(Eigen::Index rows, Eigen::Index cols) {
  return "[" + std::to_string(rows) + ", " + std::to_string(cols) + "]";
}

// Throws std::invalid_argument unless H is [n, n], b, lower, upper and x are [n] and
// lower <= upper.
void CheckArguments(int n, const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                    const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                    const Eigen::VectorXd* x) {
  if (H.rows() != n || H.cols() != n || b.size() != n || lower.size() != n || upper.size() != n ||
      x == nullptr || x->size() != n) {
    throw std::invalid_argument(
        "BoxQp::Solve: wrong argument size: expected H " + Shape(n, n) + " and vectors of " +
        std::to_string(n) + ", got H " + Shape(H.rows(), H.cols()) + ", b " +
        std::to_string(b.size()) + ", lower " + std::to_string(lower.size()) + ", upper " +
        std::to_string(upper.size()) + ", x " + (x ? std::to_string(x->size()) : "null"));
  }
  for (int i = 0; i < n; ++i) {
    if (!(lower[i] <= upper[i])) {
      throw std::invalid_argument("BoxQp::Solve: lower[" + std::to_string(i) +
                                  "] = " + std::to_string(lower[i]) +
                                  " is above upper = " + std::to_string(upper[i]));
    }
  }
}

}  // namespace

BoxQp::BoxQp(int n, BoxQpOptions options)
    : n_(n),
      options_(options),
      reduced_(n, n),
      cholesky_(n),
      gradient_(n),
      direction_(n),
      candidate_(n),
      scratch_(n),
      fixed_(n),
      fixed_last_(n) {
  if (n < 0) throw std::invalid_argument("BoxQp: size must be >= 0, got " + std::to_string(n));
}

double BoxQp::Objective(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                        const Eigen::VectorXd& x) {
  scratch_.noalias() = H * x;
  return 0.5 * x.dot(scratch_) - b.dot(x);
}

int BoxQp::FixOutwardVariables(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                               const Eigen::VectorXd& x, double* free_gradient_squared) {
  int free_count = 0;
  for (int i = 0; i < n_; ++i) {
    fixed_[i] =
        (x[i] <= lower[i] && gradient_[i] > 0.0) || (x[i] >= upper[i] && gradient_[i] < 0.0);
    if (!fixed_[i]) {
      ++free_count;
      *free_gradient_squared += gradient_[i] * gradient_[i];
    }
  }
  return free_count;
}

bool BoxQp::FactoriseFreeBlock(const Eigen::MatrixXd& H) {
  for (int c = 0; c < n_; ++c) {
    for (int r = 0; r < n_; ++r) {
      reduced_(r, c) = (fixed_[r] || fixed_[c]) ? (r == c ? 1.0 : 0.0) : H(r, c);
    }
  }
  cholesky_.compute(reduced_);
  return cholesky_.info() == Eigen::Success;
}

void BoxQp::ComputeNewtonDirection() {
  for (int i = 0; i < n_; ++i) direction_[i] = fixed_[i] ? 0.0 : -gradient_[i];
  cholesky_.solveInPlace(direction_);
  for (int i = 0; i < n_; ++i) {
    if (fixed_[i]) direction_[i] = 0.0;
  }
}

bool BoxQp::LineSearch(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                       const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                       const Eigen::VectorXd& x, double value, double* trial_value) {
  double step = 1.0;
  for (int k = 0; k < options_.max_line_search; ++k) {
    candidate_ = x + step * direction_;
    Project(lower, upper, &candidate_);
    *trial_value = Objective(H, b, candidate_);
    const double predicted = gradient_.dot(candidate_ - x);  // < 0 for a descent direction
    if (*trial_value - value <= options_.armijo * predicted) return true;
    step *= options_.backtrack;
  }
  return false;
}

BoxQpResult BoxQp::Solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                         const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                         Eigen::VectorXd* x) {
  CheckArguments(n_, H, b, lower, upper, x);
  BoxQpResult result;
  Project(lower, upper, x);
  double value = Objective(H, b, *x);
  fixed_last_.setConstant(false);
  bool factorised = false;
  for (int iteration = 0; iteration < options_.max_iterations; ++iteration) {
    result.iterations = iteration + 1;
    gradient_.noalias() = H * (*x);
    gradient_ -= b;
    double free_gradient_squared = 0.0;
    result.free_variables = FixOutwardVariables(lower, upper, *x, &free_gradient_squared);
    if (result.free_variables == 0) {
      result.status = BoxQpStatus::kAllClamped;
      break;
    }
    if (std::sqrt(free_gradient_squared) < options_.gradient_tolerance) {
      result.status = BoxQpStatus::kConverged;
      break;
    }
    if (!factorised || fixed_ != fixed_last_) {
      if (!FactoriseFreeBlock(H)) {
        result.status = BoxQpStatus::kNotPositiveDefinite;
        break;
      }
      fixed_last_ = fixed_;
      factorised = true;
    }
    ComputeNewtonDirection();
    double trial_value = value;
    if (!LineSearch(H, b, lower, upper, *x, value, &trial_value)) {
      result.status = BoxQpStatus::kSmallImprovement;
      break;
    }
    const double improvement = value - trial_value;
    *x = candidate_;
    value = trial_value;
    if (improvement <= options_.min_improvement * (1.0 + std::abs(value))) {
      result.status = BoxQpStatus::kSmallImprovement;
      break;
    }
    result.status = BoxQpStatus::kMaxIterations;
  }
  result.objective = value;
  return result;
}

}  // namespace kinema::retarget
