#include "batchirl/irl/batch_al.h"

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/irl/min_norm_point.h"

namespace batchirl {
namespace {

void check_mu(const Eigen::VectorXd& mu, Eigen::Index dim, const char* what, int iteration) {
  require(mu.size() == dim, "batch AL: {} of iteration {} has {} features, expected {}", what,
          iteration, mu.size(), dim);
  require(mu.allFinite(), "batch AL: {} of iteration {} is not finite", what, iteration);
}

}  // namespace

BatchAlResult run_batch_al(const Eigen::VectorXd& mu_expert, std::shared_ptr<const Policy> pi0,
                           const BatchAlStages& stages, const BatchAlSettings& settings) {
  require(mu_expert.size() > 0, "batch AL: expert feature expectation is empty");
  require(mu_expert.allFinite(), "batch AL: expert feature expectation is not finite");
  require(pi0 != nullptr, "batch AL: no initial policy");
  require(stages.estimate_mu && stages.solve_mdp && stages.validation_accuracy,
          "batch AL: estimate_mu, solve_mdp and validation_accuracy must all be set");
  require(settings.max_iterations >= 1, "batch AL: max_iterations must be at least 1, got {}",
          settings.max_iterations);
  require(settings.margin_tolerance >= 0, "batch AL: margin_tolerance must be >= 0");
  require(settings.accuracy_drop >= 0, "batch AL: accuracy_drop must be >= 0");

  BatchAlResult result;
  std::vector<Eigen::VectorXd> mus;
  irl::ProjectionMaxMargin projection(mu_expert);
  int consecutive_drops = 0;
  std::shared_ptr<const Policy> current = std::move(pi0);

  for (int i = 0;; ++i) {
    BatchAlIteration row;
    row.iteration = i;
    row.validation_top1 = stages.validation_accuracy(*current);
    row.mu = stages.estimate_mu(*current, i);
    check_mu(row.mu, mu_expert.size(), "feature expectation", i);
    mus.push_back(row.mu);
    result.policies.push_back(current);

    if (settings.max_margin == MaxMarginMethod::kExact) {
      irl::MaxMarginResult mm = irl::max_margin(mu_expert, mus);
      row.margin = mm.margin;
      row.w = mm.w;
      result.mixture = mm.mixture;
    } else {
      projection.add(row.mu);
      row.margin = projection.t();
      Eigen::VectorXd w = projection.w();
      row.w = row.margin > 0 ? Eigen::VectorXd(w / row.margin) : Eigen::VectorXd(w);
      result.mixture = projection.mixture();
    }
    result.w = row.w;

    if (i > 0 &&
        result.history.back().validation_top1 - row.validation_top1 > settings.accuracy_drop) {
      ++consecutive_drops;
    } else {
      consecutive_drops = 0;
    }
    result.history.push_back(row);
    if (stages.on_iteration) stages.on_iteration(i);

    if (row.margin <= settings.margin_tolerance) {
      result.stop_reason = "margin";
      break;
    }
    if (consecutive_drops >= 2) {
      result.stop_reason = "accuracy";
      break;
    }
    if (i >= settings.max_iterations) {
      result.stop_reason = "max_iterations";
      break;
    }
    current = stages.solve_mdp(row.w, i + 1);
    require(current != nullptr, "batch AL: the MDP solver returned no policy at iteration {}",
            i + 1);
  }

  // Choose the returned policy.
  const int n = static_cast<int>(result.policies.size());
  auto best_from = [&](int first) {
    int best = first;
    for (int j = first + 1; j < n; ++j) {
      if (result.history[j].validation_top1 > result.history[best].validation_top1) best = j;
    }
    return best;
  };
  switch (settings.final_policy) {
    case FinalPolicy::kBestIrl:
      result.chosen = n > 1 ? best_from(1) : 0;
      break;
    case FinalPolicy::kBest:
      result.chosen = best_from(0);
      break;
    case FinalPolicy::kLast:
      result.chosen = n - 1;
      break;
    case FinalPolicy::kMixture: {
      result.chosen = -1;
      std::vector<double> weights(result.mixture.data(),
                                  result.mixture.data() + result.mixture.size());
      for (double& x : weights) x = std::max(x, 0.0);  // projection may leave tiny negatives
      result.final_policy = std::make_shared<MixturePolicy>(result.policies, weights);
      return result;
    }
  }
  result.final_policy = result.policies[result.chosen];
  return result;
}

}  // namespace batchirl
