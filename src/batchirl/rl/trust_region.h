// The two numerical pieces of a TRPO step (Schulman et al. 2015, appendix C), kept apart from the
// policy so that they can be tested on known problems: conjugate gradient on a matrix given only
// as a product, and the backtracking line search that accepts a step only inside the trust region.
#pragma once

#include <Eigen/Core>
#include <functional>

namespace batchirl::rl {

// y = A·x for a symmetric positive definite A.
using MatVec = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

struct ConjugateGradientResult {
  Eigen::VectorXd x;
  int iterations = 0;         // products with A actually taken
  double residual_norm2 = 0;  // ‖b − A·x‖² as tracked by the recurrence
};

// Approximately solves A·x = b from x = 0 in at most `iterations` steps, stopping early once the
// squared residual drops below `residual_tol` (Schulman's cg(): 10 iterations, tol 1e-10). Only
// A·v products are needed, which is what makes a Fisher of 10⁴ parameters affordable.
ConjugateGradientResult conjugate_gradient(const MatVec& a, const Eigen::VectorXd& b,
                                           int iterations = 10, double residual_tol = 1e-10);

struct LineSearchSettings {
  int max_backtracks = 10;    // step fractions 1, 1/2, ..., 1/2⁹
  double accept_ratio = 0.1;  // actual / expected improvement must exceed this
  double max_kl = 0.01;       // a step whose mean KL exceeds this is rejected
};

struct LineSearchResult {
  bool accepted = false;
  Eigen::VectorXd x;         // the accepted point, or the start point if none was accepted
  double step_fraction = 0;  // of the full step (0 if none accepted)
  double improvement = 0;    // objective(x) − objective(x0) (0 if none accepted)
  double kl = 0;             // constraint at the accepted point (0 if none accepted)
  int evaluations = 0;       // objective evaluations (points tried)
};

// Maximises `objective` along x0 + f·full_step for f = 1, 1/2, ...: the first f whose constraint
// (mean KL) is ≤ max_kl and whose improvement is positive and at least accept_ratio × the
// first-order prediction f·expected_improve_rate is taken. The KL test is what Ho & Ermon's GAIL
// code adds to Schulman's linesearch(): the quadratic model behind the full step can be badly off,
// and a step that breaks the trust region is never taken however much it improves the surrogate.
// objective_at_x0 is passed in because the caller has it already.
LineSearchResult backtracking_line_search(
    const std::function<double(const Eigen::VectorXd&)>& objective,
    const std::function<double(const Eigen::VectorXd&)>& kl, const Eigen::VectorXd& x0,
    double objective_at_x0, const Eigen::VectorXd& full_step, double expected_improve_rate,
    const LineSearchSettings& settings = {});

}  // namespace batchirl::rl
