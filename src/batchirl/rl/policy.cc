#include "batchirl/rl/policy.h"

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl {

int argmax(std::span<const float> values) {
  int best = 0;
  for (int i = 1; i < static_cast<int>(values.size()); ++i) {
    if (values[i] > values[best]) best = i;
  }
  return best;
}

int sample_index(std::span<const float> probs, Pcg64& rng) {
  double u = rng.uniform();
  double cumulative = 0.0;
  for (int i = 0; i < static_cast<int>(probs.size()); ++i) {
    cumulative += probs[i];
    if (u < cumulative) return i;
  }
  // Rounding left u above the last cumulative sum: return the last action with mass.
  for (int i = static_cast<int>(probs.size()) - 1; i >= 0; --i) {
    if (probs[i] > 0) return i;
  }
  return 0;
}

RandomPolicy::RandomPolicy(int obs_dim, int num_actions)
    : obs_dim_(obs_dim), num_actions_(num_actions) {
  require(num_actions > 0, "random policy: num_actions must be positive, got {}", num_actions);
}

void RandomPolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  probs.setConstant(obs.rows(), num_actions_, 1.0f / static_cast<float>(num_actions_));
}

MixturePolicy::MixturePolicy(std::vector<std::shared_ptr<const Policy>> components,
                             std::vector<double> weights)
    : components_(std::move(components)), weights_(std::move(weights)) {
  require(!components_.empty(), "mixture policy: no components");
  require(components_.size() == weights_.size(), "mixture policy: {} components but {} weights",
          components_.size(), weights_.size());
  double total = 0.0;
  for (double w : weights_) {
    require(std::isfinite(w) && w >= 0.0, "mixture policy: weight {} is not a non-negative number",
            w);
    total += w;
  }
  require(total > 0.0, "mixture policy: weights sum to zero");
  for (double& w : weights_) w /= total;
  for (const auto& c : components_) {
    require(c->num_actions() == components_.front()->num_actions() &&
                c->obs_dim() == components_.front()->obs_dim(),
            "mixture policy: components disagree on observation or action dimensions");
  }
}

void MixturePolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  probs.setZero(obs.rows(), num_actions());
  RowMatrixF part;
  for (std::size_t j = 0; j < components_.size(); ++j) {
    if (weights_[j] == 0.0) continue;
    components_[j]->probabilities(obs, part);
    probs += static_cast<float>(weights_[j]) * part;
  }
}

}  // namespace batchirl
