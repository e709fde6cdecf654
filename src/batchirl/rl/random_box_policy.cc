#include "batchirl/rl/random_box_policy.h"

#include <cmath>
#include <limits>

#include "batchirl/core/error.h"

namespace batchirl {

RandomBoxPolicy::RandomBoxPolicy(int obs_dim, ActionSpace space)
    : obs_dim_(obs_dim), space_(std::move(space)) {
  require(space_.is_box(), "random policy: {} is not a Box", space_.describe());
  for (int j = 0; j < space_.dim(); ++j) {
    require(std::isfinite(space_.low()[j]) && std::isfinite(space_.high()[j]),
            "random policy: the Box {} is unbounded, nothing to draw uniformly from",
            space_.describe());
  }
}

void RandomBoxPolicy::probabilities(const RowMatrixF&, RowMatrixF&) const {
  fail("random policy: no probability table for the action space {}", space_.describe());
}

void RandomBoxPolicy::act(const RowMatrixF& obs, Pcg64* rng, ActionBatch& actions) const {
  const int dim = space_.dim();
  actions.kind = ActionKind::kContinuous;
  actions.indices.clear();
  actions.values.resize(obs.rows(), dim);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    for (int j = 0; j < dim; ++j) {
      const double lo = space_.low()[j], hi = space_.high()[j];
      actions.values(i, j) = static_cast<float>(rng ? rng->uniform(lo, hi) : 0.5 * (lo + hi));
    }
  }
}

void RandomBoxPolicy::log_prob(const RowMatrixF& obs, const ActionBatch& actions,
                               std::vector<double>& out) const {
  check_actions(actions, space_, obs.rows(), "random policy: log_prob");
  double log_density = 0.0;
  for (int j = 0; j < space_.dim(); ++j)
    log_density -= std::log(static_cast<double>(space_.high()[j]) - space_.low()[j]);
  out.resize(static_cast<std::size_t>(obs.rows()));
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    const ActionView a = actions.at(i);
    out[i] = space_.contains(a) ? log_density : -std::numeric_limits<double>::infinity();
  }
}

std::shared_ptr<Policy> make_random_policy(int obs_dim, const ActionSpace& space) {
  if (space.is_box()) return std::make_shared<RandomBoxPolicy>(obs_dim, space);
  return std::make_shared<RandomPolicy>(obs_dim, space.n());
}

bool is_random_policy(const Policy& policy) {
  return dynamic_cast<const RandomPolicy*>(&policy) != nullptr ||
         dynamic_cast<const RandomBoxPolicy*>(&policy) != nullptr;
}

}  // namespace batchirl
