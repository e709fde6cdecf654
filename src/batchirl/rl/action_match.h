// Action matching on held-out demonstrations: the fraction of transitions whose demonstrated
// action is among the policy's k highest-scoring actions (top-1 and top-3 in the thesis), or for
// Box actions the squared error of the policy's greedy action.
#pragma once

#include <optional>

#include "batchirl/data/dataset.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

// Ties get fractional credit: with the demonstrated action a, h actions scoring strictly higher
// and t actions scoring equal to a (a included), a transition counts clamp((k − h)/t, 0, 1), the
// probability that a lands in the top k under a uniformly random tie-break. So a uniform policy
// scores exactly k/|A| on any data, and two tied best actions get 1/2 each at k = 1.
// Empty when k ≥ |A|: every action is then in the top k, and a metric that cannot tell policies
// apart is not reported as 1. Throws Error for k < 1, continuous actions, empty data or a policy
// that does not fit the data.
std::optional<double> top_k_match(const Policy& policy, const Dataset& data, int k);

// Top-1 as a number for callers that must compare policies (the apprenticeship loop's validation
// accuracy, TRIL's training history): top_k_match(policy, data, 1), which every dataset with at
// least 2 actions defines; 1 for a one-action dataset, where every policy plays the only action
// and so all policies tie (the pipeline refuses such data, so no report shows that 1).
double top1_accuracy(const Policy& policy, const Dataset& data);

// Action match for Box actions: the mean over transitions and action dimensions of
// (a_greedy(s) − a)², where a_greedy is the policy's greedy action (μ(s) for a Gaussian) and a
// the demonstrated one, in the actions' raw units. Throws Error for discrete actions, empty data
// or a policy that does not fit the data.
double greedy_action_mse(const Policy& policy, const Dataset& data);

}  // namespace batchirl
