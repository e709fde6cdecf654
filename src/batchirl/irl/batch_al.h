// Batch apprenticeship learning (thesis Algorithm 3; Abbeel & Ng 2004, max-margin variant):
// starting from π0, repeat { μ^{π_i} by an off-policy estimator (DSFN); w = argmax-margin against
// μ_E over {μ_j}; π_{i+1} = MDP solver on the batch with r = wᵀφ(s,a) }. The loop only sees three
// callbacks, so it is independent of how μ, the policy and the accuracy are computed — and never
// touches an environment.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

enum class MaxMarginMethod {
  kExact,
  kProjection
};  // Wolfe min-norm point, or Abbeel-Ng projection

// Which policy the run returns.
//   kBestIrl: the π_j (j ≥ 1, i.e. found by the IRL loop) with the highest validation top-1 action
//             match; ties to the earliest. The default: it is what a batch user can select without
//             a simulator, and it reflects the IRL result rather than the warm start.
//   kBest:    the same over all π_j including π0.
//   kMixture: Abbeel-Ng's mixture with the weights λ of the final max-margin solve.
//   kLast:    the last policy.
enum class FinalPolicy { kBestIrl, kBest, kMixture, kLast };

struct BatchAlSettings {
  int max_iterations = 10;        // thesis §4.5.2: at most 10 IRL iterations
  double margin_tolerance = 0.1;  // stop once the max-margin t ≤ 0.1 (φ, w normalised)
  // Stop when the validation top-1 action match fell by more than this (absolute) from one
  // iteration to the next, for two consecutive iterations (thesis §4.5.2's second condition).
  double accuracy_drop = 0.05;
  MaxMarginMethod max_margin = MaxMarginMethod::kExact;
  FinalPolicy final_policy = FinalPolicy::kBestIrl;
};
BATCHIRL_ENUM(MaxMarginMethod, {MaxMarginMethod::kExact, "exact"},
              {MaxMarginMethod::kProjection, "projection"})
BATCHIRL_ENUM(FinalPolicy, {FinalPolicy::kBestIrl, "best_irl"}, {FinalPolicy::kBest, "best"},
              {FinalPolicy::kMixture, "mixture"}, {FinalPolicy::kLast, "last"})
BATCHIRL_SETTINGS(BatchAlSettings, max_iterations, margin_tolerance, accuracy_drop, max_margin,
                  final_policy)

struct BatchAlStages {
  // μ^π (d values) for a candidate policy, e.g. by DSFN on the batch.
  std::function<Eigen::VectorXd(const Policy&, int iteration)> estimate_mu;
  // An optimal policy for r(s,a) = wᵀφ(s,a), e.g. offline Double DQN on the batch.
  std::function<std::shared_ptr<const Policy>(const Eigen::VectorXd& w, int iteration)> solve_mdp;
  // Validation top-1 action match of a policy on held-out demonstrations.
  std::function<double(const Policy&)> validation_accuracy;
  // Called after each iteration's record is complete (logging, checkpoints); may be empty.
  std::function<void(int iteration)> on_iteration;
};

// One row of the history: π_i with its μ, its accuracy, and the max-margin solve that followed it.
struct BatchAlIteration {
  int iteration = 0;           // i of π_i (0 = the warm start)
  double validation_top1 = 0;  // of π_i
  Eigen::VectorXd mu;          // μ^{π_i}
  double margin = 0;           // t after adding μ^{π_i}: min over the hull of ‖μ_E − μ̄‖
  Eigen::VectorXd w;           // the reward weights from that solve (unit norm; zero if t = 0)
};

struct BatchAlResult {
  std::vector<std::shared_ptr<const Policy>> policies;  // π_0 .. π_n
  std::vector<BatchAlIteration> history;                // one per policy
  Eigen::VectorXd w;                                    // the last reward weights
  Eigen::VectorXd mixture;  // λ over policies from the last solve (exact method: on the simplex)
  std::string stop_reason;  // "margin", "accuracy", "max_iterations"
  int chosen = 0;           // index of the returned single policy (-1 for the mixture)
  std::shared_ptr<const Policy> final_policy;
};

// Throws Error if mu_expert is empty or not finite, a stage is missing, or settings are impossible.
BatchAlResult run_batch_al(const Eigen::VectorXd& mu_expert, std::shared_ptr<const Policy> pi0,
                           const BatchAlStages& stages, const BatchAlSettings& settings = {});


}  // namespace batchirl
