// A box-constrained quadratic program, the inner step of the IK solver:
//
//   minimise  f(x) = ½ xᵀ H x − bᵀ x   subject to   lower ≤ x ≤ upper   (element-wise)
//
// with H symmetric positive definite ([n, n]) and bounds that may be ±infinity. The IK passes
// the Gauss–Newton normal equations as H and b, and as bounds the distance of every joint to
// its limits (intersected with a trust region), so a step never leaves the joint limits: the
// limits are constraints of the step, not a clamp applied after it.
//
// Method: projected Newton (Bertsekas 1982, as in Tassa et al. 2014 "Control-limited
// differential dynamic programming"). Each iteration fixes the variables that sit on a bound
// with the gradient pushing outwards, takes the Newton step of the free variables (a Cholesky
// factorisation of H restricted to them), and backtracks along the projected path until the
// Armijo condition holds. The restriction is factorised in place, as H with the fixed rows and
// columns replaced by the identity, so the factorisation always has size n and never allocates.
//
// Allocation: the constructor allocates everything for size n; Solve allocates nothing.
// Threading: one BoxQp per thread (it is a workspace).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace kinema::retarget {

struct BoxQpOptions {
  int max_iterations = 30;            // projected Newton iterations
  double gradient_tolerance = 1e-10;  // stop when |∇f| over the free variables is below this
  double min_improvement = 1e-12;  // stop when an iteration improves f by less than this (relative)
  double armijo = 0.1;             // sufficient-decrease constant of the line search
  double backtrack = 0.5;          // step shrink factor of the line search
  int max_line_search = 30;        // halvings before the line search gives up
};

enum class BoxQpStatus {
  kConverged,            // the projected gradient vanished (a KKT point, hence the minimum)
  kSmallImprovement,     // f stopped improving (within min_improvement)
  kAllClamped,           // every variable is on a bound, pushed outwards: a vertex of the box
  kMaxIterations,        // the iteration limit was reached; x is feasible and better than the start
  kNotPositiveDefinite,  // the free block of H is not positive definite; x is the feasible start
};

struct BoxQpResult {
  BoxQpStatus status = BoxQpStatus::kConverged;
  int iterations = 0;
  int free_variables = 0;  // variables not fixed on a bound at the end
  double objective = 0.0;  // f(x) at the returned x
};

class BoxQp {
 public:
  explicit BoxQp(int n, BoxQpOptions options = {});

  // Minimises f over the box, starting from x (projected onto the box first). On return x is
  // feasible (lower ≤ x ≤ upper exactly) whatever the status. Requirements: H is [n, n], b,
  // lower, upper and x are [n], lower ≤ upper; violations throw std::invalid_argument naming the
  // sizes (checked before anything else, so no allocation happens on the good path).
  BoxQpResult Solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                    const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, Eigen::VectorXd* x);

  int size() const { return n_; }
  const BoxQpOptions& options() const { return options_; }

 private:
  double Objective(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, const Eigen::VectorXd& x);
  // The steps of one iteration of Solve, in order.
  // Fixes the variables on a bound whose gradient pushes them outwards (fixed_); returns the
  // count of the others and adds the squares of their gradients to *free_gradient_squared.
  int FixOutwardVariables(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                          const Eigen::VectorXd& x, double* free_gradient_squared);
  // Factorises H restricted to the free variables (reduced_, cholesky_); false if that block
  // is not positive definite.
  bool FactoriseFreeBlock(const Eigen::MatrixXd& H);
  // The Newton step of the free variables into direction_; the fixed ones do not move.
  void ComputeNewtonDirection();
  // Backtracks along the projected path P(x + α direction_) until the Armijo condition holds:
  // true with the point in candidate_ and its objective in *trial_value, false if none does.
  bool LineSearch(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, const Eigen::VectorXd& lower,
                  const Eigen::VectorXd& upper, const Eigen::VectorXd& x, double value,
                  double* trial_value);

  int n_;
  BoxQpOptions options_;
  Eigen::MatrixXd reduced_;               // [n, n] H with fixed rows/columns set to identity
  Eigen::LLT<Eigen::MatrixXd> cholesky_;  // of reduced_
  Eigen::VectorXd gradient_;              // [n] H x − b
  Eigen::VectorXd direction_;             // [n] Newton step of the free variables
  Eigen::VectorXd candidate_;             // [n] projected trial point
  Eigen::VectorXd scratch_;               // [n] H x products
  Eigen::Matrix<bool, Eigen::Dynamic, 1> fixed_;       // [n] variable held on a bound
  Eigen::Matrix<bool, Eigen::Dynamic, 1> fixed_last_;  // [n] previous iteration's set
};

}  // namespace kinema::retarget
