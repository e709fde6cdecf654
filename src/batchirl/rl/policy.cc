#include "batchirl/rl/policy.h"

#include <algorithm>
#include <cmath>
#include <limits>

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

void check_actions(const ActionBatch& actions, const ActionSpace& space, int64_t n,
                   const std::string& who) {
  require(actions.kind == space.kind(), "{}: got {} actions for the action space {}", who,
          actions.kind == ActionKind::kDiscrete ? "Discrete" : "Box", space.describe());
  require(actions.size() == n, "{}: {} actions for {} observations", who, actions.size(), n);
  if (space.is_discrete()) {
    for (int64_t i = 0; i < n; ++i) {
      const int32_t a = actions.indices[i];
      require(a >= 0 && a < space.n(), "{}: action {} of row {} is outside [0, {})", who, a, i,
              space.n());
    }
  } else {
    require(actions.values.cols() == space.dim(), "{}: actions have {} values, {} needs {}", who,
            actions.values.cols(), space.describe(), space.dim());
  }
}

void Policy::act(const RowMatrixF& obs, Pcg64* rng, ActionBatch& actions) const {
  const ActionSpace space = action_space();
  require(space.is_discrete(), "{} policy: no act() for the action space {}", name(),
          space.describe());
  RowMatrixF probs;
  probabilities(obs, probs);
  actions.kind = ActionKind::kDiscrete;
  actions.values.resize(0, 0);
  actions.indices.resize(static_cast<std::size_t>(obs.rows()));
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    std::span<const float> row(probs.row(i).data(), static_cast<std::size_t>(probs.cols()));
    actions.indices[i] = rng ? sample_index(row, *rng) : argmax(row);
  }
}

void Policy::log_prob(const RowMatrixF& obs, const ActionBatch& actions,
                      std::vector<double>& out) const {
  const ActionSpace space = action_space();
  require(space.is_discrete(), "{} policy: no log_prob() for the action space {}", name(),
          space.describe());
  check_actions(actions, space, obs.rows(), name() + " policy: log_prob");
  RowMatrixF probs;
  probabilities(obs, probs);
  out.resize(static_cast<std::size_t>(obs.rows()));
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    out[i] = std::log(static_cast<double>(probs(i, actions.indices[i])));
  }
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
                c->obs_dim() == components_.front()->obs_dim() &&
                c->action_space().same_kind_and_size(components_.front()->action_space()),
            "mixture policy: components disagree on observation or action dimensions");
  }
}

void MixturePolicy::act(const RowMatrixF& obs, Pcg64* rng, ActionBatch& actions) const {
  if (action_space().is_discrete()) {
    Policy::act(obs, rng, actions);
    return;
  }
  require(rng != nullptr,
          "mixture policy: a mixture of Box policies has no greedy action (act with an rng, or "
          "follow one component per episode)");
  // Per row: a component by its weight (one uniform draw), then that component's draw.
  const std::vector<float> weights(weights_.begin(), weights_.end());
  actions.kind = ActionKind::kContinuous;
  actions.indices.clear();
  actions.values.resize(obs.rows(), action_space().dim());
  RowMatrixF one(1, obs.cols());
  ActionBatch part;
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    const int j = sample_index(weights, *rng);
    one = obs.row(i);
    components_[j]->act(one, rng, part);
    actions.values.row(i) = part.values.row(0);
  }
}

void MixturePolicy::log_prob(const RowMatrixF& obs, const ActionBatch& actions,
                             std::vector<double>& out) const {
  if (action_space().is_discrete()) {
    Policy::log_prob(obs, actions, out);
    return;
  }
  // log Σ_j λ_j π_j(a|s), by log-sum-exp so that small densities do not underflow.
  std::vector<std::vector<double>> parts;
  std::vector<double> log_weights;
  for (std::size_t j = 0; j < components_.size(); ++j) {
    if (weights_[j] == 0.0) continue;
    parts.emplace_back();
    components_[j]->log_prob(obs, actions, parts.back());
    log_weights.push_back(std::log(weights_[j]));
  }
  out.assign(static_cast<std::size_t>(obs.rows()), 0.0);
  for (std::size_t i = 0; i < out.size(); ++i) {
    double top = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < parts.size(); ++k)
      top = std::max(top, log_weights[k] + parts[k][i]);
    if (std::isinf(top)) {
      out[i] = top;
      continue;
    }
    double sum = 0.0;
    for (std::size_t k = 0; k < parts.size(); ++k)
      sum += std::exp(log_weights[k] + parts[k][i] - top);
    out[i] = top + std::log(sum);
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
