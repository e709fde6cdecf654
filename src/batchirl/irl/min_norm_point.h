// The max-margin step of batch apprenticeship learning (thesis Algorithm 3; Abbeel & Ng 2004, eq.
// 10-12): max_{|w|<=1} min_j w'(mu_E - mu_j) equals, by minimax duality, the distance from mu_E to
// conv{mu_j}. We solve that as the minimum-norm point of conv{mu_E - mu_j} with Wolfe's (1976)
// algorithm, exactly (no QP library), and also offer Abbeel & Ng's iterative projection method.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace batchirl::irl {

struct MinNormPointSettings {
  // Stop when |x|^2 - min_j x'p_j <= tolerance * max_j |p_j|^2 (Wolfe's Z1, relative).
  double tolerance = 1e-12;
  // Barycentric weights at or below this count as zero in the minor cycle (Wolfe's Z3).
  double weight_tolerance = 1e-12;
  // |x| <= zero_tolerance * max_j |p_j| is taken as the origin lying in the hull.
  double zero_tolerance = 1e-10;
  int max_iterations = 10000;  // major cycles; Wolfe terminates finitely, this only guards rounding
};

struct MinNormPoint {
  Eigen::VectorXd point;   // x = P lambda, the point of conv{columns of P} nearest the origin
  Eigen::VectorXd lambda;  // on the simplex, one weight per column
  int iterations = 0;      // major cycles used
};

// Minimum-norm point of the convex hull of the columns of points (d x m, m >= 1, finite).
MinNormPoint min_norm_point(const Eigen::MatrixXd& points,
                            const MinNormPointSettings& settings = {});

struct MaxMarginResult {
  Eigen::VectorXd w;        // unit (mu_E - mu_bar)/|mu_E - mu_bar|; zero when mu_E is in the hull
  Eigen::VectorXd mixture;  // lambda over the mu_j, on the simplex
  double margin = 0.0;      // |mu_E - mu_bar| = min_j w'(mu_E - mu_j) at the optimum
  Eigen::VectorXd mu_bar;   // sum_j lambda_j mu_j, the projection of mu_E onto conv{mu_j}
  int iterations = 0;
};

// mus: d x m, one policy's feature expectation per column. Throws Error on empty input, a
// dimension mismatch or a non-finite entry.
MaxMarginResult max_margin(const Eigen::VectorXd& mu_expert, const Eigen::MatrixXd& mus,
                           const MinNormPointSettings& settings = {});
MaxMarginResult max_margin(const Eigen::VectorXd& mu_expert,
                           const std::vector<Eigen::VectorXd>& mus,
                           const MinNormPointSettings& settings = {});

struct ProjectionSettings {
  // Abbeel & Ng project onto the line through mu_bar and mu_i (step c unbounded). With clamping,
  // c is kept in [0, 1] so mu_bar stays in the hull and the mixture stays on the simplex.
  bool clamp_to_segment = false;
};

// Abbeel & Ng's projection method: mu_bar_0 = mu_0; then
//   mu_bar_i = mu_bar_{i-1} + c (mu_i - mu_bar_{i-1}),
//   c = (mu_i - mu_bar_{i-1})'(mu_E - mu_bar_{i-1}) / |mu_i - mu_bar_{i-1}|^2,
// w = mu_E - mu_bar, t = |w|. (The authors' code scales the sum by the direction,
// (mu_bar + c) * a; this is the textbook formula.)
class ProjectionMaxMargin {
 public:
  explicit ProjectionMaxMargin(Eigen::VectorXd mu_expert, const ProjectionSettings& settings = {});

  // Adds the newest policy's feature expectation and updates mu_bar.
  void add(const Eigen::VectorXd& mu);

  std::size_t size() const { return static_cast<std::size_t>(mixture_.size()); }
  // These need at least one add().
  const Eigen::VectorXd& mu_bar() const;
  Eigen::VectorXd w() const;  // mu_E - mu_bar (not normalised, as in Abbeel & Ng)
  double t() const;           // |mu_E - mu_bar|
  // lambda with mu_bar = sum_j lambda_j mu_j, summing to 1 (negative entries are possible
  // without clamping, when a step leaves the segment).
  const Eigen::VectorXd& mixture() const;
  double last_step() const { return last_step_; }  // c of the latest add()

 private:
  Eigen::VectorXd mu_expert_;
  ProjectionSettings settings_;
  Eigen::VectorXd mu_bar_;
  Eigen::VectorXd mixture_;
  double last_step_ = 1.0;
};

}  // namespace batchirl::irl
