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
#include <utility>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/core/types.h"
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
//   kMixture: Abbeel-Ng's mixture with the weights λ of the final max-margin solve (restricted to
//             the loop's policies: a contrast policy is never returned; renormalised).
//   kLast:    the last policy.
enum class FinalPolicy { kBestIrl, kBest, kMixture, kLast };

// When the loop stops (every rule also stops after max_iterations solves).
//   kThesis: thesis §4.5.2 — the max-margin t ≤ margin_tolerance, or the validation top-1 fell by
//            more than accuracy_drop twice in a row. Every π_j and contrast is in the max-margin
//            set.
//   kNoise:  batchirl's rule. A π_j whose gap ‖μ_E − μ^{π_j}‖ is within the estimator's noise τ is
//            *matched*: it is indistinguishable from the expert, so a hyperplane against it would
//            be fitted to noise. Matched policies leave the max-margin set (w separates μ_E from
//            the contrasts and the unmatched policies only), and the loop stops once the newest
//            π_i (i ≥ min_iterations) is matched. τ = max(bootstrap quantile of ‖μ_E* − μ_E‖ over
//            expert episodes resampled with replacement, match_fraction · the nearest contrast's
//            gap): data-derived, unlike the thesis's constant 0.1 in feature units.
//   kNone:   run all max_iterations (for ablations).
enum class StopRule { kThesis, kNoise, kNone };

// Fixed non-expert policies whose μ joins the max-margin set from the start (never returned).
//   kUniform: the uniform random policy, μ estimated off-policy by the same μ-model (Abbeel & Ng's
//             π^(0) is random: the first hyperplane then separates the expert from chance, even
//             when the warm start π0 already matches the expert on the batch).
//   kUniformModel: the same policy, its μ from imagined rollouts in TRIL's transition model
//             (il/model_rollout.h says why: off-policy estimates of a policy that takes the
//             actions the expert never took collapse); tril+dsfn only.
//   kAuto (default): kUniformModel where most of the train split's expert episodes end
//             terminated (the goal tasks: MountainCar, Acrobot) and the method has a transition
//             model, kUniform otherwise (time-limit episodes: CartPole; lstd-mu). Measured in
//             results/loop-ablation/before-auto/: on seeds 0–1 and a fresh seed 2 the contrast
//             this rule picks gave the better reward transfer in every env × size group, and
//             imitation is the same either way.
enum class Contrast { kNone, kUniform, kUniformModel, kAuto };

struct BatchAlSettings {
  int max_iterations = 10;  // thesis §4.5.2: at most 10 IRL iterations
  StopRule stop_rule = StopRule::kNoise;
  Contrast contrast = Contrast::kAuto;
  // kThesis: stop once the max-margin t ≤ 0.1 (φ, w normalised).
  double margin_tolerance = 0.1;
  // kThesis: stop when the validation top-1 action match fell by more than this (absolute) from
  // one iteration to the next, for two consecutive iterations (thesis §4.5.2's second condition).
  double accuracy_drop = 0.05;
  // kNoise: τ's two parts and the solves made before a matched policy may stop the loop.
  double match_fraction = 0.1;
  int bootstrap_samples = 200;
  double bootstrap_quantile = 0.95;
  int min_iterations = 1;
  // kUniformModel: imagined episodes, and their halt where they leave the batch's support
  // (il/model_rollout.h; 0 = never halt).
  int model_rollouts = 256;
  double model_halt_distance = 0.0;
  uint64_t seed = 0;  // the bootstrap's draws (the run sets it from its own seed)
  MaxMarginMethod max_margin = MaxMarginMethod::kExact;
  FinalPolicy final_policy = FinalPolicy::kBestIrl;
};
BATCHIRL_ENUM(MaxMarginMethod, {MaxMarginMethod::kExact, "exact"},
              {MaxMarginMethod::kProjection, "projection"})
BATCHIRL_ENUM(FinalPolicy, {FinalPolicy::kBestIrl, "best_irl"}, {FinalPolicy::kBest, "best"},
              {FinalPolicy::kMixture, "mixture"}, {FinalPolicy::kLast, "last"})
BATCHIRL_ENUM(StopRule, {StopRule::kThesis, "thesis"}, {StopRule::kNoise, "noise"},
              {StopRule::kNone, "none"})
BATCHIRL_ENUM(Contrast, {Contrast::kNone, "none"}, {Contrast::kUniform, "uniform"},
              {Contrast::kUniformModel, "uniform_model"}, {Contrast::kAuto, "auto"})
// max_iterations ≥ 1, tolerances ≥ 0, match_fraction in [0, 1], bootstrap_samples ≥ 1, quantile
// in (0, 1], 0 ≤ min_iterations ≤ max_iterations.
void validate(const BatchAlSettings& s);
BATCHIRL_SETTINGS(BatchAlSettings, max_iterations, stop_rule, contrast, margin_tolerance,
                  accuracy_drop, match_fraction, bootstrap_samples, bootstrap_quantile,
                  min_iterations, model_rollouts, model_halt_distance, seed, max_margin,
                  final_policy)

// What the loop is matched against: the expert's μ_E, optionally the per-episode rows it is the
// mean of (for the bootstrap τ), and the contrast policies' μ.
struct BatchAlProblem {
  Eigen::VectorXd mu_expert;
  RowMatrixD expert_episodes;  // E × d, mean = mu_expert; empty: no bootstrap part of τ
  struct ContrastMu {
    std::string name;
    Eigen::VectorXd mu;
    std::string estimated_by = "off_policy";  // or "model_rollouts" (result.json records it)
  };
  std::vector<ContrastMu> contrasts;
};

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
  double gap = 0;              // ‖μ_E − μ^{π_i}‖
  bool matched = false;        // kNoise: gap ≤ τ (π_i left the max-margin set)
  double margin = 0;  // t of the solve after π_i: min over the hull of ‖μ_E − μ̄‖
  Eigen::VectorXd w;  // the reward weights from that solve (unit norm; zero if t = 0)
};

struct BatchAlResult {
  std::vector<std::shared_ptr<const Policy>> policies;  // π_0 .. π_n
  std::vector<BatchAlIteration> history;                // one per policy
  Eigen::VectorXd w;                                    // the last reward weights
  // λ of the last solve over its set, in this order: the contrasts, then the unmatched π_j by
  // index (all π_j unless kNoise). mixture_members names them ("uniform", "pi_3", ...).
  Eigen::VectorXd mixture;
  std::vector<std::string> mixture_members;
  std::vector<int> mixture_policy;  // per member: its index in `policies`, −1 for a contrast
  std::string stop_reason;          // "margin", "accuracy", "matched", "max_iterations"
  double tolerance = 0;             // kNoise: τ (else margin_tolerance)
  double tolerance_bootstrap = 0;   // kNoise: τ's bootstrap part (0 with < 2 expert episodes)
  double tolerance_contrast = 0;    // kNoise: τ's contrast part (0 without a contrast)
  int chosen = 0;                   // index of the returned single policy (-1 for the mixture)
  std::shared_ptr<const Policy> final_policy;
};

// Throws Error if mu_expert is empty or not finite, a contrast or episode row does not fit it, a
// stage is missing, or settings are impossible.
BatchAlResult run_batch_al(const BatchAlProblem& problem, std::shared_ptr<const Policy> pi0,
                           const BatchAlStages& stages, const BatchAlSettings& settings = {});

// kNoise's τ parts for a problem (exposed for tests and logs): {bootstrap, contrast}.
std::pair<double, double> noise_tolerance(const BatchAlProblem& problem,
                                          const BatchAlSettings& settings);

}  // namespace batchirl
