#include "batchirl/rl/action_match.h"

#include "batchirl/core/error.h"

namespace batchirl {

double top_k_match(const Policy& policy, const Dataset& data, int k) {
  require(data.action_kind == ActionKind::kDiscrete, "action match: needs discrete actions");
  require(data.num_transitions() > 0, "action match: the dataset has no transitions");
  require(k >= 1, "action match: k must be at least 1, got {}", k);
  require(policy.obs_dim() == data.obs_dim() && policy.num_actions() == data.num_actions,
          "action match: policy ({} obs, {} actions) does not fit the data ({} obs, {} actions)",
          policy.obs_dim(), policy.num_actions(), data.obs_dim(), data.num_actions);
  RowMatrixF scores;
  policy.action_scores(data.observations, scores);
  int64_t hits = 0;
  for (int64_t i = 0; i < data.num_transitions(); ++i) {
    int a = data.actions[i];
    float s = scores(i, a);
    // Rank of a = actions scoring strictly higher, plus equal-scoring ones with a lower index.
    int rank = 0;
    for (int b = 0; b < scores.cols(); ++b) {
      if (scores(i, b) > s || (scores(i, b) == s && b < a)) ++rank;
    }
    if (rank < k) ++hits;
  }
  return static_cast<double>(hits) / static_cast<double>(data.num_transitions());
}

}  // namespace batchirl
