#include "batchirl/rl/trust_region.h"

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl::rl {

ConjugateGradientResult conjugate_gradient(const MatVec& a, const Eigen::VectorXd& b,
                                           int iterations, double residual_tol) {
  require(iterations >= 0, "conjugate gradient: iterations must be >= 0, got {}", iterations);
  ConjugateGradientResult result;
  result.x = Eigen::VectorXd::Zero(b.size());
  Eigen::VectorXd r = b;  // residual b − A·x with x = 0
  Eigen::VectorXd p = r;
  double rr = r.squaredNorm();
  for (int i = 0; i < iterations && rr >= residual_tol; ++i) {
    const Eigen::VectorXd ap = a(p);
    require(ap.size() == b.size(), "conjugate gradient: A·p has {} entries, b {}", ap.size(),
            b.size());
    const double pap = p.dot(ap);
    // A not positive definite along p (or p = 0): stop with what we have rather than divide by
    // a non-positive curvature, which would step in a meaningless direction.
    if (!(pap > 0)) break;
    const double alpha = rr / pap;
    result.x += alpha * p;
    r -= alpha * ap;
    const double rr_new = r.squaredNorm();
    p = r + (rr_new / rr) * p;
    rr = rr_new;
    result.iterations = i + 1;
  }
  result.residual_norm2 = rr;
  return result;
}

LineSearchResult backtracking_line_search(
    const std::function<double(const Eigen::VectorXd&)>& objective,
    const std::function<double(const Eigen::VectorXd&)>& kl, const Eigen::VectorXd& x0,
    double objective_at_x0, const Eigen::VectorXd& full_step, double expected_improve_rate,
    const LineSearchSettings& settings) {
  require(settings.max_backtracks >= 1, "line search: max_backtracks must be >= 1");
  require(settings.max_kl > 0, "line search: max_kl must be positive");
  LineSearchResult result;
  result.x = x0;
  double fraction = 1.0;
  for (int n = 0; n < settings.max_backtracks; ++n, fraction *= 0.5) {
    const Eigen::VectorXd x = x0 + fraction * full_step;
    const double value = objective(x);
    ++result.evaluations;
    const double improvement = value - objective_at_x0;
    const double expected = expected_improve_rate * fraction;
    const double ratio = improvement / expected;
    if (!std::isfinite(value) || !(improvement > 0) || !(ratio > settings.accept_ratio)) continue;
    const double d = kl(x);
    if (!(d <= settings.max_kl)) continue;  // NaN KL is rejected too
    result.accepted = true;
    result.x = x;
    result.step_fraction = fraction;
    result.improvement = improvement;
    result.kl = d;
    return result;
  }
  return result;
}

}  // namespace batchirl::rl
