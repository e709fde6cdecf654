#include "batchirl/rl/action_match.h"

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

void check_fits(const Policy& policy, const Dataset& data, int k) {
  require(data.action_kind == ActionKind::kDiscrete, "action match: needs discrete actions");
  require(data.num_transitions() > 0, "action match: the dataset has no transitions");
  require(k >= 1, "action match: k must be at least 1, got {}", k);
  require(policy.obs_dim() == data.obs_dim() && policy.num_actions() == data.num_actions,
          "action match: policy ({} obs, {} actions) does not fit the data ({} obs, {} actions)",
          policy.obs_dim(), policy.num_actions(), data.obs_dim(), data.num_actions);
}

}  // namespace

std::optional<double> top_k_match(const Policy& policy, const Dataset& data, int k) {
  check_fits(policy, data, k);
  if (k >= data.num_actions) return std::nullopt;
  RowMatrixF scores;
  policy.action_scores(data.observations, scores);
  // Credit clamp(k − h, 0, t)/t, summed per tie count t as an integer numerator with one division
  // per t: a tie-free policy gets hits/N exactly as a plain count, a uniform one k/|A| exactly.
  std::vector<int64_t> numerator(static_cast<std::size_t>(data.num_actions) + 1, 0);
  for (int64_t i = 0; i < data.num_transitions(); ++i) {
    const int a = data.actions[i];
    const float s = scores(i, a);
    int higher = 0, tied = 0;  // tied includes a itself
    for (int b = 0; b < scores.cols(); ++b) {
      higher += scores(i, b) > s;
      tied += scores(i, b) == s;
    }
    if (tied == 0) continue;  // a NaN score for a: no credit
    // a's rank is uniform over higher .. higher + tied − 1; the number of those ranks below k.
    numerator[static_cast<std::size_t>(tied)] += std::clamp(k - higher, 0, tied);
  }
  const double n = static_cast<double>(data.num_transitions());
  double match = 0;
  for (std::size_t t = 1; t < numerator.size(); ++t) {
    if (numerator[t] == 0) continue;
    match += static_cast<double>(numerator[t]) / (static_cast<double>(t) * n);
  }
  return match;
}

double top1_accuracy(const Policy& policy, const Dataset& data) {
  const std::optional<double> top1 = top_k_match(policy, data, 1);
  return top1 ? *top1 : 1.0;
}

double greedy_action_mse(const Policy& policy, const Dataset& data) {
  require(data.action_kind == ActionKind::kContinuous, "action mse: needs continuous actions");
  require(data.num_transitions() > 0, "action mse: the dataset has no transitions");
  const ActionSpace space = policy.action_space();
  require(
      policy.obs_dim() == data.obs_dim() && space.is_box() && space.dim() == data.act_dim(),
      "action mse: policy ({} obs, {}) does not fit the data ({} obs, {} action dims)",
      policy.obs_dim(),
      space.is_box() ? fmt::format("{} action dims", space.dim()) : std::string("discrete actions"),
      data.obs_dim(), data.act_dim());
  ActionBatch greedy;
  policy.act(data.observations, nullptr, greedy);
  const RowMatrixF& a = data.continuous_actions;
  return (greedy.values.cast<double>() - a.cast<double>()).squaredNorm() /
         static_cast<double>(a.size());
}

}  // namespace batchirl
