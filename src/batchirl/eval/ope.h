// Off-policy evaluation (OPE): how good is a policy π, estimated from a batch of episodes alone,
// with no simulator. Two estimators, both for discrete actions:
//
// * Fitted Q Evaluation (FQE, Le, Voloshin & Yue 2019): Q_{k+1} is regressed on the targets
//   r + γ·(1 − terminated)·Σ_a π(a|s′)·Q_k(s′, a) over the batch's transitions (the expectation
//   under π's probabilities, so stochastic policies work), then V^π = mean over the episodes'
//   first states of Σ_a π(a|s0)·Q(s0, a). Truncated transitions bootstrap, as in every batchirl
//   learner, so FQE estimates the infinite-horizon discounted value (the state carries no time).
//   It needs no behaviour policy, but it extrapolates where π takes actions the batch never shows.
// * Weighted per-decision importance sampling (PDWIS, Precup et al. 2000; weighted form as in
//   Thomas 2015) with a behaviour policy b: ρ_{i,t} = Π_{t′≤t} π(a|s)/b(a|s) and
//   V = Σ_t γ^t · Σ_i ρ_{i,t}·r_{i,t} / Σ_i ρ_{i,t}. It estimates the discounted return over the
//   episodes as recorded (nothing after a truncation), needs b, and has no model bias, but its
//   variance grows with the horizon and with how far π is from b (see the effective sample size).
//
// Both report a percentile bootstrap confidence interval over episodes (resampled with
// replacement). The reward is the dataset's recorded reward or a learned one (r = wᵀφ, or any
// function of (s, a)), given per transition as OpeRewards.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/data/dataset.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

// The reward OPE evaluates in: one value per transition of the dataset it was made for.
struct OpeRewards {
  std::string kind = "recorded";  // "recorded" | "learned" (the results say which)
  std::vector<double> values;     // values[i] = r(s_i, a_i)
};
// The dataset's own rewards. Error naming the transition if one is not finite.
OpeRewards recorded_rewards(const Dataset& data);
// r(s, a) = wᵀφ(s, a) (a run's learned reward). Error if φ does not fit the data or w does not
// fit φ.
OpeRewards linear_rewards(const Dataset& data, const FeatureMap& phi, const Eigen::VectorXd& w);
// Any reward of one observation and action.
using RewardFunction = std::function<double(std::span<const float> obs, int action)>;
OpeRewards function_rewards(const Dataset& data, const RewardFunction& reward,
                            std::string kind = "learned");

struct FqeSettings {
  double gamma = 0.99;  // in [0, 1)
  // The Q-network: tanh hidden layers, |A| linear outputs (rl::q_architecture), input
  // standardised with mean/std fitted on the batch's states.
  std::vector<int> hidden{64, 64};
  double lr = 3e-4;  // Adam (thesis Table 4.5.3; 1e-3 made the estimate swing by ±0.1 on sepsis)
  int batch_size = 256;
  // Gradient steps in all; the regression targets are recomputed from a frozen copy of the
  // network (the target network, Q_k) every target_update_every steps, so the run makes
  // iterations / target_update_every FQE iterations. Each refresh evaluates the targets of every
  // transition once (π(·|s′) itself is computed once, before the first).
  int64_t iterations = 20000;
  int64_t target_update_every = 100;
  double grad_clip_norm = 10.0;  // global-norm gradient clip, as the DQN solver
  // Start-state bootstrap resamples (B) and the percentile interval's level.
  int bootstrap = 200;
  double ci_level = 0.95;
  uint64_t seed = 0;  // network init (seed), minibatches (seed + 1), bootstrap (seed + 2)
};
void validate(const FqeSettings& s);
BATCHIRL_SETTINGS(FqeSettings, gamma, hidden, lr, batch_size, iterations, target_update_every,
                  grad_clip_norm, bootstrap, ci_level, seed)

struct WisSettings {
  double gamma = 0.99;  // in [0, 1)
  // b(a|s) is floored at this before dividing: a behaviour model (TRIL's π0, BC) can give a
  // recorded action a probability near 0, and one such step must not make one episode carry all
  // the weight by an arbitrarily large factor. Only ratios where b is that small are changed.
  double behaviour_floor = 1e-3;
  int bootstrap = 200;  // episode resamples (B) for the percentile interval
  double ci_level = 0.95;
  uint64_t seed = 0;  // the bootstrap's resamples
};
void validate(const WisSettings& s);
BATCHIRL_SETTINGS(WisSettings, gamma, behaviour_floor, bootstrap, ci_level, seed)

struct OpeResult {
  std::string method;  // "fqe" | "wis"
  std::string reward;  // OpeRewards::kind
  double estimate = 0.0;
  double ci_low = 0.0, ci_high = 0.0;  // percentile bootstrap interval at ci_level
  double ci_level = 0.95;
  // How the interval was made: FQE "start-state bootstrap, Q fitted once" (refitting Q per
  // resample would cost B fits; so it shows the spread of the start states, not Q's own error);
  // WIS "episode bootstrap".
  std::string ci;
  // What is estimated: FQE "infinite (truncated transitions bootstrap)", WIS "recorded episodes".
  std::string horizon;
  double gamma = 0.0;
  int episodes = 0;
  int64_t transitions = 0;
  // WIS: effective sample size of the episodes' final weights, (Σ w)² / Σ w², in [0, episodes]
  // (1 = one episode carries everything), and how many episodes have weight > 0.
  std::optional<double> ess;
  std::optional<int> nonzero_weight_episodes;
  // WIS: the steps t at which some episode still has weight > 0, and the longest episode. Where
  // the first is smaller (a greedy policy that every episode leaves by then), the estimate counts
  // only those steps: it is of a shorter horizon, and biased low for a positive reward.
  std::optional<int> weighted_steps, longest_episode;
  std::string note;  // why there is no estimate, else empty
  // FQE: root mean squared Bellman residual Q(s,a) − (r + γ(1 − terminated)·Σ_a′ π(a′|s′)Q(s′,a′))
  // of the final network over every transition, in reward units (near 0: Q is a fixed point of
  // π's Bellman operator on the batch; it says nothing about extrapolation to unseen actions).
  std::optional<double> bellman_rmse;
  double seconds = 0.0;
  nlohmann::json settings;  // the settings as run
  // The bootstrap's B estimates, in resample order (not in the JSON): estimators run with the
  // same seed on the same data resample the same episode ids, so these pair up across policies.
  std::vector<double> replicates;
  // A mixture's per-component results and weights (combine_mixture), else empty.
  std::vector<OpeResult> components;
  std::vector<double> component_weights;
};
nlohmann::json to_json(const OpeResult& result);

// The policy as `batchirl eval` acts with it (eval/evaluate.h), which is what its true value and
// return measure: the uniform random policy samples, every other policy acts greedily — one-hot
// on argmax π(·|s), ties to the lowest index. A MixturePolicy is not a single policy here (eval
// draws one component per episode): evaluate its components and combine_mixture them.
std::shared_ptr<const Policy> as_evaluated(std::shared_ptr<const Policy> policy);

// The per-episode mixture Σ_j λ_j π_j (Abbeel & Ng; how eval rolls a mixture out) has value
// Σ_j λ_j V^{π_j}: the estimate and each bootstrap replicate are those weighted sums of the
// components' (made with one seed on one dataset, so their replicates pair up), the interval is
// the percentile interval of the summed replicates. ess and the diagnostics stay per component.
// Error if the parts disagree on method, reward, episodes or replicate count.
OpeResult combine_mixture(const std::vector<OpeResult>& parts, const std::vector<double>& weights);

// FQE of policy over data (every episode's first state is a start state). Error (one line) for
// continuous actions, an empty dataset, rewards that do not fit the data or are not finite, a
// policy of another observation width or action count, a policy whose probabilities are not a
// distribution, or settings out of range (naming the field).
OpeResult fqe(const Dataset& data, const Policy& policy, const OpeRewards& rewards,
              const FqeSettings& settings = {});

// Weighted per-decision importance sampling of policy with behaviour `behaviour`. Episodes that
// end before the longest keep their last weight and earn 0 afterwards (the absorbing form, so
// that each step's normaliser counts every episode). A deterministic (greedy) policy's
// probabilities are used as they are (0/1): an episode stops counting at its first action the
// policy would not take. Error as fqe. If π gives probability 0 to the first action of every
// episode, nothing is left to weight: the estimate and interval are NaN (null in the JSON),
// weighted_steps is 0 and `note` says why (not an error: FQE, run beside it, still has an answer).
// Error for a dataset whose time index skips steps (its weights would miss some decisions).
OpeResult wis(const Dataset& data, const Policy& policy, const Policy& behaviour,
              const OpeRewards& rewards, const WisSettings& settings = {});

// How much of the batch shows the actions the evaluated policy takes. FQE's estimate is only as
// good as the batch's coverage of π's actions: on expert-only data its error is a few percent for
// policies that mostly agree with the logged actions and unbounded for the rest
// (results/ope-calibration/). Both shares are means over the batch's transitions of π's
// probability mass:
//   logged_action_share      E_i[π(a_i | s_i)]: on the logged action (for a greedy π, the share
//                            of states where it takes the logged action);
//   behaviour_supported_share E_i[Σ_a π(a|s_i)·1{b(a|s_i) ≥ threshold}]: on actions a behaviour
//                            model b (the run's π0) gives at least `threshold` (none without b).
// The support share is the behaviour's where there is one (a stochastic behaviour, as a
// clinician, logs only one of the actions it takes), else the logged one; `warning` is non-empty
// when it is below kOpeSupportWarnBelow.
inline constexpr double kOpeSupportThreshold = 0.05;
inline constexpr double kOpeSupportWarnBelow = 0.8;
struct ActionSupport {
  double logged_action_share = 0.0;
  std::optional<double> behaviour_supported_share;
  double threshold = kOpeSupportThreshold;
  double support_share() const {
    return behaviour_supported_share ? *behaviour_supported_share : logged_action_share;
  }
  std::string warning;
};
// Error as fqe for a policy (or behaviour) that does not fit the data. behaviour may be null.
ActionSupport action_support(const Dataset& data, const Policy& policy, const Policy* behaviour,
                             double threshold = kOpeSupportThreshold);
// The warning for s's shares ("" when the support share is at least kOpeSupportWarnBelow).
std::string support_warning(const ActionSupport& s);
nlohmann::json to_json(const ActionSupport& support);

// The PDWIS estimate alone from per-episode step ratios π/b and rewards (ratios[i][t],
// rewards[i][t]), over the episodes `ids` (repeats allowed: a bootstrap resample). NaN if every
// episode's weight is 0 at t = 0. From the first step at which every weight is 0 on, nothing is
// added (no episode says anything about π there); weighted_steps, if given, receives how many
// steps were weighted. Exposed for tests.
double pdwis_estimate(const std::vector<std::vector<double>>& ratios,
                      const std::vector<std::vector<double>>& rewards, std::span<const int> ids,
                      double gamma, int* weighted_steps = nullptr);

}  // namespace batchirl
