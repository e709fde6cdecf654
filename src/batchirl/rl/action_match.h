// Action matching on held-out demonstrations: the fraction of transitions whose demonstrated
// action is among the policy's k highest-scoring actions (top-1 and top-3 in the thesis).
#pragma once

#include "batchirl/data/dataset.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

// Ties in the scores are broken toward the lower action index (as argmax), so a uniform policy
// gets exactly the share of demonstrated actions among the k lowest indices.
double top_k_match(const Policy& policy, const Dataset& data, int k);

}  // namespace batchirl
