#include "batchirl/irl/batch_al.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/irl/min_norm_point.h"

namespace batchirl {
namespace {

void check_mu(const Eigen::VectorXd& mu, Eigen::Index dim, const std::string& what, int iteration) {
  require(mu.size() == dim, "batch AL: {} of iteration {} has {} features, expected {}", what,
          iteration, mu.size(), dim);
  require(mu.allFinite(), "batch AL: {} of iteration {} is not finite", what, iteration);
}

}  // namespace

void validate(const BatchAlSettings& s) {
  require(s.max_iterations >= 1, "max_iterations: must be at least 1, got {}", s.max_iterations);
  require(s.margin_tolerance >= 0, "margin_tolerance: must be >= 0, got {}", s.margin_tolerance);
  require(s.accuracy_drop >= 0, "accuracy_drop: must be >= 0, got {}", s.accuracy_drop);
  require(s.match_fraction >= 0 && s.match_fraction <= 1,
          "match_fraction: must be in [0, 1], got {}", s.match_fraction);
  require(s.bootstrap_samples >= 1, "bootstrap_samples: must be at least 1, got {}",
          s.bootstrap_samples);
  require(s.bootstrap_quantile > 0 && s.bootstrap_quantile <= 1,
          "bootstrap_quantile: must be in (0, 1], got {}", s.bootstrap_quantile);
  require(s.model_rollouts >= 1, "model_rollouts: must be >= 1, got {}", s.model_rollouts);
  require(s.model_halt_distance >= 0 && std::isfinite(s.model_halt_distance),
          "model_halt_distance: must be a finite number >= 0, got {}", s.model_halt_distance);
  require(s.min_iterations >= 0 && s.min_iterations <= s.max_iterations,
          "min_iterations: must be in [0, max_iterations = {}], got {}", s.max_iterations,
          s.min_iterations);
}

std::pair<double, double> noise_tolerance(const BatchAlProblem& problem,
                                          const BatchAlSettings& settings) {
  double boot = 0.0;
  const RowMatrixD& rows = problem.expert_episodes;
  const Eigen::Index e = rows.rows();
  if (e >= 2) {
    // Resample whole expert episodes: the spread of μ_E a different draw of E episodes would give.
    Pcg64 rng(settings.seed);
    std::vector<double> dist(static_cast<std::size_t>(settings.bootstrap_samples));
    Eigen::VectorXd mean(rows.cols());
    for (double& d : dist) {
      mean.setZero();
      for (Eigen::Index k = 0; k < e; ++k) {
        mean +=
            rows.row(static_cast<Eigen::Index>(rng.below(static_cast<uint64_t>(e)))).transpose();
      }
      d = (mean / static_cast<double>(e) - problem.mu_expert).norm();
    }
    std::sort(dist.begin(), dist.end());
    const auto idx = static_cast<std::size_t>(
        std::ceil(settings.bootstrap_quantile * static_cast<double>(dist.size())) - 1);
    boot = dist[std::min(idx, dist.size() - 1)];
  }
  double contrast = 0.0;
  if (!problem.contrasts.empty()) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& c : problem.contrasts)
      nearest = std::min(nearest, (problem.mu_expert - c.mu).norm());
    contrast = settings.match_fraction * nearest;
  }
  return {boot, contrast};
}

BatchAlResult run_batch_al(const BatchAlProblem& problem, std::shared_ptr<const Policy> pi0,
                           const BatchAlStages& stages, const BatchAlSettings& settings) {
  const Eigen::VectorXd& mu_expert = problem.mu_expert;
  require(mu_expert.size() > 0, "batch AL: expert feature expectation is empty");
  require(mu_expert.allFinite(), "batch AL: expert feature expectation is not finite");
  require(pi0 != nullptr, "batch AL: no initial policy");
  require(stages.estimate_mu && stages.solve_mdp && stages.validation_accuracy,
          "batch AL: estimate_mu, solve_mdp and validation_accuracy must all be set");
  validate(settings);
  if (problem.expert_episodes.size() > 0) {
    require(problem.expert_episodes.cols() == mu_expert.size(),
            "batch AL: expert episode rows have {} features, expected {}",
            problem.expert_episodes.cols(), mu_expert.size());
    require(problem.expert_episodes.allFinite(), "batch AL: expert episode rows are not finite");
  }
  for (const auto& c : problem.contrasts) check_mu(c.mu, mu_expert.size(), "contrast " + c.name, 0);

  BatchAlResult result;
  const bool noise = settings.stop_rule == StopRule::kNoise;
  if (noise) {
    std::tie(result.tolerance_bootstrap, result.tolerance_contrast) =
        noise_tolerance(problem, settings);
    result.tolerance = std::max(result.tolerance_bootstrap, result.tolerance_contrast);
  } else {
    result.tolerance = settings.margin_tolerance;
  }

  // The max-margin set: contrasts first, then the π_j that take part (all, or the unmatched).
  std::vector<Eigen::VectorXd> set_mu;
  std::vector<std::string> set_names;
  std::vector<int> set_policy;  // index into result.policies, -1 for a contrast
  irl::ProjectionMaxMargin projection(mu_expert);
  auto add_to_set = [&](const Eigen::VectorXd& mu, const std::string& name, int policy) {
    set_mu.push_back(mu);
    set_names.push_back(name);
    set_policy.push_back(policy);
    projection.add(mu);
  };
  for (const auto& c : problem.contrasts) add_to_set(c.mu, c.name, -1);

  int consecutive_drops = 0;
  std::shared_ptr<const Policy> current = std::move(pi0);
  for (int i = 0;; ++i) {
    BatchAlIteration row;
    row.iteration = i;
    row.validation_top1 = stages.validation_accuracy(*current);
    row.mu = stages.estimate_mu(*current, i);
    check_mu(row.mu, mu_expert.size(), "feature expectation", i);
    row.gap = (mu_expert - row.mu).norm();
    row.matched = noise && row.gap <= result.tolerance;
    result.policies.push_back(current);
    if (!row.matched) add_to_set(row.mu, fmt::format("pi_{}", i), i);

    if (set_mu.empty()) {
      // Only under kNoise without a contrast: every policy matches, there is nothing to separate.
      row.margin = 0;
      row.w = Eigen::VectorXd::Zero(mu_expert.size());
      result.mixture.resize(0);
    } else if (settings.max_margin == MaxMarginMethod::kExact) {
      irl::MaxMarginResult mm = irl::max_margin(mu_expert, set_mu);
      row.margin = mm.margin;
      row.w = mm.w;
      result.mixture = mm.mixture;
    } else {
      row.margin = projection.t();
      Eigen::VectorXd w = projection.w();
      row.w = row.margin > 0 ? Eigen::VectorXd(w / row.margin) : Eigen::VectorXd(w);
      result.mixture = projection.mixture();
    }
    result.mixture_members = set_names;
    result.mixture_policy = set_policy;
    result.w = row.w;

    if (i > 0 &&
        result.history.back().validation_top1 - row.validation_top1 > settings.accuracy_drop) {
      ++consecutive_drops;
    } else {
      consecutive_drops = 0;
    }
    result.history.push_back(row);
    if (stages.on_iteration) stages.on_iteration(i);

    if (settings.stop_rule == StopRule::kThesis) {
      if (row.margin <= settings.margin_tolerance) {
        result.stop_reason = "margin";
        break;
      }
      if (consecutive_drops >= 2) {
        result.stop_reason = "accuracy";
        break;
      }
    } else if (noise) {
      if ((row.matched && i >= settings.min_iterations) || set_mu.empty()) {
        result.stop_reason = "matched";
        break;
      }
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
  FinalPolicy choice = settings.final_policy;
  if (choice == FinalPolicy::kMixture) {
    std::vector<std::shared_ptr<const Policy>> members;
    std::vector<double> weights;
    for (Eigen::Index k = 0; k < result.mixture.size(); ++k) {
      const int p = set_policy[static_cast<std::size_t>(k)];
      if (p < 0) continue;  // a contrast is never returned
      members.push_back(result.policies[static_cast<std::size_t>(p)]);
      weights.push_back(std::max(result.mixture[k], 0.0));  // projection may leave tiny negatives
    }
    double total = 0;
    for (double x : weights) total += x;
    if (total > 0) {
      result.chosen = -1;
      result.final_policy = std::make_shared<MixturePolicy>(members, weights);
      return result;
    }
    // All weight on contrasts (or no unmatched policy): no mixture of the loop's policies exists.
    result.stop_reason += "; mixture empty, best_irl returned";
    choice = FinalPolicy::kBestIrl;
  }
  switch (choice) {
    case FinalPolicy::kBestIrl:
      result.chosen = n > 1 ? best_from(1) : 0;
      break;
    case FinalPolicy::kBest:
      result.chosen = best_from(0);
      break;
    case FinalPolicy::kLast:
    case FinalPolicy::kMixture:
      result.chosen = n - 1;
      break;
  }
  result.final_policy = result.policies[result.chosen];
  return result;
}

}  // namespace batchirl
