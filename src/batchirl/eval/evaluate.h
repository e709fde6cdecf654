// One evaluation of a policy, shared by `batchirl demo`, `batchirl eval` and the experiment grid's
// cells: simulator rollouts from given start seeds, the expert and a uniform random policy on the
// same start states, the normalised return, and top-k action match on given held-out episodes.
//
// How a policy acts (one rule for every caller and for the expert and random references alike):
// a uniform RandomPolicy samples its actions (its argmax would always be action 0); every other
// policy acts greedily. A MixturePolicy is not uniform random: it acts greedily and follows one
// component per episode (RolloutSettings::mixture_per_episode).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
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
};

struct TopKMatch {
  int k = 1;                    // as requested (the reported name: top-k)
  std::optional<double> match;  // share of held-out transitions; none without held-out data or
                                // when k ≥ |A|
};

struct EvalResult {
  ReturnStats policy;
  std::optional<ReturnStats> expert;  // when an expert was given
  ReturnStats random;                 // the uniform random policy on the same starts
  // (R − R_random) / (R_expert − R_random); none without an expert or when the expert does not
  // beat random (each caller decides what to show then).
  std::optional<double> normalized_return;
  std::vector<TopKMatch> top_k;  // one per EvalSettings::top_k, in that order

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

// mean_return, std_return, expert_return, random_return, normalized_return and top<k> per
// requested k (null where the result has no value), as `batchirl eval --json` and the grid's
// eval.json write them; callers add their own context keys (env, seeds, ...).
nlohmann::json to_json(const EvalResult& result);

}  // namespace batchirl
