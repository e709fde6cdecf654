// One evaluation of a policy, shared by `batchirl demo`, `batchirl eval` and the experiment grid's
// cells: simulator rollouts from given start seeds, the expert and a uniform random policy on the
// same start states, the normalised return, top-k action match on given held-out episodes and,
// with a discount, the value error of thesis Definition 2 under the true reward.
//
// How a policy acts (one rule for every caller and for the expert and random references alike):
// a uniform RandomPolicy samples its actions (its argmax would always be action 0); every other
// policy acts greedily. A MixturePolicy is not uniform random: it acts greedily and follows one
// component per episode (RolloutSettings::mixture_per_episode).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "batchirl/data/dataset.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/policy.h"
#include "batchirl/rl/rollout.h"

namespace batchirl {

struct EvalSettings {
  int episodes = 100;
  // Episode k starts from reset(seed + k) for the policy, the expert and the random policy; a
  // sampling policy draws its actions from a Pcg64 seeded from seed.
  uint64_t seed = 0;
  // The top-k action matches to report (rl/action_match.h: ties get fractional credit); a k ≥ |A|
  // has no value (top-3 on a 3-action task would be 1 for every policy).
  std::vector<int> top_k = {1, 3};
  // Which set the held-out episodes are, naming the top-k keys (<set>_top<k>): "test" (held-out
  // expert episodes: `eval --demos`, a run's test episodes, the grids' separately recorded ones)
  // or "validation" (a run's validation episodes, which early stopping and selection have seen).
  std::string heldout_set = "test";
  // When set, every rollout's discounted return Σ_t γ^t r_t (true reward, t from 0) is recorded
  // for the policy, the expert and random, and the value error follows.
  std::optional<double> gamma;
  // The expert acts on env.state() (RolloutSettings::act_on_state): the navigation task's
  // hand-crafted expert, which observation noise must not reach (il/hypercube.h).
  bool expert_acts_on_state = false;
};

struct TopKMatch {
  int k = 1;                    // as requested (the reported name: top-k)
  std::optional<double> match;  // share of held-out transitions; none without held-out data or
                                // when k ≥ |A|
};

// Mean discounted returns estimate E_s0[V(s0)] over the evaluation's start states.
struct DiscountedReturns {
  double gamma = 1.0;
  ReturnStats policy;                 // returns hold the discounted returns; lengths as rolled out
  std::optional<ReturnStats> expert;  // when an expert was given
  ReturnStats random;
};

struct EvalResult {
  ReturnStats policy;
  std::optional<ReturnStats> expert;  // when an expert was given
  ReturnStats random;                 // the uniform random policy on the same starts
  // (R − R_random) / (R_expert − R_random); none without an expert or when the expert does not
  // beat random (each caller decides what to show then).
  std::optional<double> normalized_return;
  std::vector<TopKMatch> top_k;  // one per EvalSettings::top_k, in that order
  // Box actions: the greedy action's squared error on the held-out data (rl/action_match.h's
  // greedy_action_mse), the action match Box actions have; none for discrete or no data.
  std::optional<double> action_mse;
  std::string heldout_set = "test";             // EvalSettings::heldout_set
  std::optional<DiscountedReturns> discounted;  // with EvalSettings::gamma
  // Value error (thesis Definition 2): |E_s0[V^πE(s0)] − E_s0[V^π(s0)]| with the true reward,
  // discounted by γ, from the expert's and the policy's rollouts on the same start states; none
  // without an expert or a gamma.
  std::optional<double> value_error;

  // The match of a requested k; none if k was not requested, no held-out data was given or
  // k ≥ |A|.
  std::optional<double> top(int k) const;
};

// True for the uniform random policy, the one policy that samples its actions when evaluated.
bool is_uniform_random(const Policy& policy);

// The rollout settings by which `policy` acts under the rule above.
RolloutSettings eval_rollout_settings(const Policy& policy, const EvalSettings& settings);

// expert and heldout may be null (no expert return / normalisation; no action match). Throws
// Error if the policy or the expert does not fit env, or the held-out data does not fit the policy.
EvalResult evaluate(Env& env, const Policy& policy, const Policy* expert, const Dataset* heldout,
                    const EvalSettings& settings);

// mean_return, std_return, expert_return, random_return, normalized_return, <set>_top<k> per
// requested k (e.g. test_top1 or validation_top1), <set>_action_mse (Box held-out data only),
// and the unlabelled top<k> that exp/report.cc
// and scripts/control-table.py still read, gamma, discounted_return,
// expert_discounted_return, random_discounted_return and value_error (null where the result has
// no value), as `batchirl eval --json` and the grid's eval.json write them; callers add their own
// context keys (env, seeds, ...).
nlohmann::json to_json(const EvalResult& result);

}  // namespace batchirl
