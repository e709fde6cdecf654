#include "batchirl/irl/min_norm_point.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <utility>

#include "batchirl/core/error.h"

namespace batchirl::irl {
namespace {

// Barycentric weights (summing to 1) of the point of aff{P_s : s in corral} nearest the origin.
// Written as min |p0 + D beta| with D = [p_s - p0], solved by a rank-revealing least squares so an
// (almost) affinely dependent corral still gives the right point.
Eigen::VectorXd affine_minimizer(const Eigen::MatrixXd& points,
                                 const std::vector<Eigen::Index>& corral) {
  const auto k = static_cast<Eigen::Index>(corral.size());
  Eigen::VectorXd alpha(k);
  if (k == 1) {
    alpha[0] = 1.0;
    return alpha;
  }
  const Eigen::VectorXd p0 = points.col(corral[0]);
  Eigen::MatrixXd d(points.rows(), k - 1);
  for (Eigen::Index i = 1; i < k; ++i) d.col(i - 1) = points.col(corral[i]) - p0;
  Eigen::VectorXd beta = d.completeOrthogonalDecomposition().solve(-p0);
  alpha[0] = 1.0 - beta.sum();
  alpha.tail(k - 1) = beta;
  return alpha;
}

Eigen::VectorXd combine(const Eigen::MatrixXd& points, const std::vector<Eigen::Index>& corral,
                        const std::vector<double>& weights) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(points.rows());
  for (std::size_t i = 0; i < corral.size(); ++i) x += weights[i] * points.col(corral[i]);
  return x;
}

void check_settings(const MinNormPointSettings& s) {
  require(std::isfinite(s.tolerance) && s.tolerance >= 0.0,
          "min-norm point: tolerance must be finite and >= 0 (got {})", s.tolerance);
  require(std::isfinite(s.weight_tolerance) && s.weight_tolerance >= 0.0,
          "min-norm point: weight_tolerance must be finite and >= 0 (got {})", s.weight_tolerance);
  require(std::isfinite(s.zero_tolerance) && s.zero_tolerance >= 0.0,
          "min-norm point: zero_tolerance must be finite and >= 0 (got {})", s.zero_tolerance);
  require(s.max_iterations >= 1, "min-norm point: max_iterations must be >= 1 (got {})",
          s.max_iterations);
}

}  // namespace

MinNormPoint min_norm_point(const Eigen::MatrixXd& points, const MinNormPointSettings& settings) {
  check_settings(settings);
  const Eigen::Index m = points.cols();
  require(m >= 1, "min-norm point: the point set is empty");
  require(points.rows() >= 1, "min-norm point: points have dimension 0");
  for (Eigen::Index j = 0; j < m; ++j) {
    require(points.col(j).allFinite(), "min-norm point: point {} has a non-finite entry", j);
  }

  const Eigen::VectorXd norms2 = points.colwise().squaredNorm().transpose();
  const double scale = norms2.maxCoeff();  // max_j |p_j|^2: every tolerance is relative to it
  Eigen::Index first = 0;
  norms2.minCoeff(&first);

  // The corral: its points and their (strictly positive) convex weights.
  std::vector<Eigen::Index> corral = {first};
  std::vector<double> lambda = {1.0};
  Eigen::VectorXd x = points.col(first);
  int iterations = 0;

  while (iterations < settings.max_iterations && scale > 0.0) {
    const double xx = x.squaredNorm();
    if (xx <= settings.zero_tolerance * settings.zero_tolerance * scale) break;  // origin in hull
    // Major cycle: the point most in the descent direction -x.
    Eigen::Index j = 0;
    const double best = (points.transpose() * x).minCoeff(&j);
    if (best >= xx - settings.tolerance * scale) break;  // x'p_j >= |x|^2 for all j: optimal
    if (std::find(corral.begin(), corral.end(), j) != corral.end()) break;  // rounding stall
    ++iterations;

    const std::vector<Eigen::Index> old_corral = corral;
    const std::vector<double> old_lambda = lambda;
    corral.push_back(j);
    lambda.push_back(0.0);

    // Minor cycles: move towards the affine minimiser of the corral; while it leaves the simplex,
    // stop at the boundary and drop the points whose weight hit zero. Each pass drops at least
    // one point, so this ends within |corral| passes.
    while (true) {
      const Eigen::VectorXd alpha = affine_minimizer(points, corral);
      const auto k = corral.size();
      bool interior = true;
      for (std::size_t i = 0; i < k; ++i)
        interior = interior && alpha[i] > settings.weight_tolerance;
      if (interior) {
        for (std::size_t i = 0; i < k; ++i) lambda[i] = alpha[i];
        break;
      }
      // Largest step theta in [0, 1] along lambda -> alpha that keeps every weight >= 0.
      // Not interior, so at least one weight blocks; the first blocking one always sets theta.
      double theta = 1.0;
      std::size_t blocking = k;
      for (std::size_t i = 0; i < k; ++i) {
        if (alpha[i] > settings.weight_tolerance) continue;
        const double denom = lambda[i] - alpha[i];
        const double t = denom > 0.0 ? lambda[i] / denom : 0.0;
        if (blocking == k || t < theta) {
          theta = t;
          blocking = i;
        }
      }
      theta = std::clamp(theta, 0.0, 1.0);
      std::vector<Eigen::Index> kept;
      std::vector<double> kept_lambda;
      double sum = 0.0;
      for (std::size_t i = 0; i < k; ++i) {
        double l = (1.0 - theta) * lambda[i] + theta * alpha[i];
        if (i == blocking || l <= settings.weight_tolerance) continue;
        kept.push_back(corral[i]);
        kept_lambda.push_back(l);
        sum += l;
      }
      if (kept.empty()) {  // only possible through rounding: fall back to the entering point
        kept = {j};
        kept_lambda = {1.0};
        sum = 1.0;
      }
      for (double& l : kept_lambda) l /= sum;
      corral = std::move(kept);
      lambda = std::move(kept_lambda);
    }

    Eigen::VectorXd next = combine(points, corral, lambda);
    if (next.squaredNorm() >= xx) {  // no progress left at this precision: keep the better point
      corral = old_corral;
      lambda = old_lambda;
      break;
    }
    x = std::move(next);
  }

  MinNormPoint out;
  out.lambda = Eigen::VectorXd::Zero(m);
  for (std::size_t i = 0; i < corral.size(); ++i) out.lambda[corral[i]] = lambda[i];
  out.point = points * out.lambda;
  out.iterations = iterations;
  return out;
}

MaxMarginResult max_margin(const Eigen::VectorXd& mu_expert, const Eigen::MatrixXd& mus,
                           const MinNormPointSettings& settings) {
  require(mu_expert.size() >= 1, "max margin: mu_E is empty");
  require(mu_expert.allFinite(), "max margin: mu_E has a non-finite entry");
  require(mus.cols() >= 1, "max margin: no policy feature expectations given");
  require(mus.rows() == mu_expert.size(),
          "max margin: policy feature expectations have dimension {} but mu_E has {}", mus.rows(),
          mu_expert.size());
  for (Eigen::Index j = 0; j < mus.cols(); ++j) {
    require(mus.col(j).allFinite(), "max margin: mu_{} has a non-finite entry", j);
  }
  const Eigen::MatrixXd diffs = (-mus).colwise() + mu_expert;  // columns mu_E - mu_j
  const MinNormPoint mnp = min_norm_point(diffs, settings);

  MaxMarginResult r;
  r.mixture = mnp.lambda;
  r.mu_bar = mus * mnp.lambda;
  r.iterations = mnp.iterations;
  const Eigen::VectorXd gap = mu_expert - r.mu_bar;
  const double norm = gap.norm();
  const double scale = std::sqrt(diffs.colwise().squaredNorm().maxCoeff());
  if (norm <= settings.zero_tolerance * scale) {
    r.margin = 0.0;
    r.w = Eigen::VectorXd::Zero(mu_expert.size());
  } else {
    r.margin = norm;
    r.w = gap / norm;
  }
  return r;
}

MaxMarginResult max_margin(const Eigen::VectorXd& mu_expert,
                           const std::vector<Eigen::VectorXd>& mus,
                           const MinNormPointSettings& settings) {
  require(!mus.empty(), "max margin: no policy feature expectations given");
  Eigen::MatrixXd m(mu_expert.size(), static_cast<Eigen::Index>(mus.size()));
  for (std::size_t j = 0; j < mus.size(); ++j) {
    require(mus[j].size() == mu_expert.size(), "max margin: mu_{} has dimension {} but mu_E has {}",
            j, mus[j].size(), mu_expert.size());
    m.col(static_cast<Eigen::Index>(j)) = mus[j];
  }
  return max_margin(mu_expert, m, settings);
}

// ---- Abbeel & Ng projection ----

ProjectionMaxMargin::ProjectionMaxMargin(Eigen::VectorXd mu_expert,
                                         const ProjectionSettings& settings)
    : mu_expert_(std::move(mu_expert)), settings_(settings) {
  require(mu_expert_.size() >= 1, "projection: mu_E is empty");
  require(mu_expert_.allFinite(), "projection: mu_E has a non-finite entry");
}

void ProjectionMaxMargin::add(const Eigen::VectorXd& mu) {
  const Eigen::Index n = mixture_.size();
  require(mu.size() == mu_expert_.size(), "projection: mu_{} has dimension {} but mu_E has {}", n,
          mu.size(), mu_expert_.size());
  require(mu.allFinite(), "projection: mu_{} has a non-finite entry", n);
  if (n == 0) {
    mu_bar_ = mu;
    mixture_ = Eigen::VectorXd::Ones(1);
    last_step_ = 1.0;
    return;
  }
  const Eigen::VectorXd a = mu - mu_bar_;          // direction to the new policy
  const Eigen::VectorXd b = mu_expert_ - mu_bar_;  // direction to the expert
  const double aa = a.squaredNorm();
  // A policy that repeats mu_bar adds no direction: keep mu_bar, give it weight 0.
  double c = aa > 0.0 ? a.dot(b) / aa : 0.0;
  if (settings_.clamp_to_segment) c = std::clamp(c, 0.0, 1.0);
  mu_bar_ += c * a;  // mu_bar + (a'b / |a|^2) a
  mixture_.conservativeResize(n + 1);
  mixture_.head(n) *= (1.0 - c);
  mixture_[n] = c;
  last_step_ = c;
}

const Eigen::VectorXd& ProjectionMaxMargin::mu_bar() const {
  require(mixture_.size() > 0, "projection: no policy added yet");
  return mu_bar_;
}

Eigen::VectorXd ProjectionMaxMargin::w() const { return mu_expert_ - mu_bar(); }

double ProjectionMaxMargin::t() const { return w().norm(); }

const Eigen::VectorXd& ProjectionMaxMargin::mixture() const {
  require(mixture_.size() > 0, "projection: no policy added yet");
  return mixture_;
}

}  // namespace batchirl::irl
