#include "batchirl/rl/softmax_q_policy.h"

#include <cmath>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl::rl {

SoftmaxQPolicy::SoftmaxQPolicy(std::shared_ptr<const QPolicy> q, double tau)
    : q_(std::move(q)), tau_(tau) {
  require(q_ != nullptr, "softmax policy: no Q-network");
  require(std::isfinite(tau) && tau > 0, "softmax policy: tau must be finite and > 0, got {}", tau);
}

void SoftmaxQPolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  RowMatrixF q;
  q_->q_values(obs, q);
  require(q.allFinite(), "softmax policy: the Q-network gave non-finite values");
  const Eigen::Index na = q.cols();
  probs.resize(q.rows(), na);
  std::vector<double> e(static_cast<std::size_t>(na));
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    // Shifted by the row's max: exp never overflows, and the best action's term is exactly 1.
    const double m = static_cast<double>(q.row(i).maxCoeff());
    double sum = 0.0;
    for (Eigen::Index a = 0; a < na; ++a) {
      e[a] = std::exp((static_cast<double>(q(i, a)) - m) / tau_);
      sum += e[a];
    }
    for (Eigen::Index a = 0; a < na; ++a) probs(i, a) = static_cast<float>(e[a] / sum);
  }
}

void SoftmaxQPolicy::action_scores(const RowMatrixF& obs, RowMatrixF& scores) const {
  q_->q_values(obs, scores);
}

}  // namespace batchirl::rl
