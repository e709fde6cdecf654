// Greedy policies over a Q-network, and the support constraint of the offline solver: the
// network's architecture, its observation normaliser from an env's Box, the greedy QPolicy that
// model files hold, and SupportConstrainedPolicy, which restricts the greedy choice to the actions
// a behaviour model supports (discrete BCQ's rule, OfflineDqnSettings::bcq_threshold).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "batchirl/core/types.h"
#include "batchirl/env/env.h"
#include "batchirl/nn/architecture.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/policy.h"

namespace batchirl::rl {

// The Q-network architecture: one part "q", hidden tanh layers, num_actions linear outputs.
nn::Architecture q_architecture(int obs_dim, int num_actions, const std::vector<int>& hidden);

// The normaliser from an observation Box: centre and half-width where both bounds are finite,
// mean 0 / std 1 elsewhere.
nn::Normalizer box_normalizer(const EnvSpec& spec);

// Greedy policy over a Q-network: one-hot probabilities of argmax Q (ties to the lowest action),
// action_scores = Q-values. Owns the network and its optional input normaliser.
class QPolicy : public Policy {
 public:
  QPolicy(nn::Network<float> network, std::optional<nn::Normalizer> normalizer);
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  void action_scores(const RowMatrixF& obs, RowMatrixF& scores) const override;
  std::string name() const override { return "dqn"; }
  // Q(s, ·) for raw observations.
  void q_values(const RowMatrixF& obs, RowMatrixF& q) const;
  const nn::Network<float>& network() const { return network_; }
  const std::optional<nn::Normalizer>& normalizer() const { return normalizer_; }

  // nn/model_io layout; metadata is stored verbatim (e.g. a JSON summary).
  void save(const std::filesystem::path& path, const std::string& metadata = "") const;
  // Error (naming the file) unless the file holds a Q-network: one part "q" on the network input.
  static std::shared_ptr<QPolicy> load(const std::filesystem::path& path);

 private:
  nn::Network<float> network_;
  std::optional<nn::Normalizer> normalizer_;
  int obs_dim_, num_actions_;
};

// The value support_penalty gives an unsupported action: low enough that no Q-value beats it.
inline constexpr float kUnsupportedPenalty = -1e9f;

// penalty (n x |A|) = 0 where π_b(a|s) ≥ threshold · max_a' π_b(a'|s), else kUnsupportedPenalty.
// The most probable action is always supported, so every row keeps at least one action.
void support_penalty(const Policy& behavior, const RowMatrixF& obs, double threshold,
                     RowMatrixF& penalty);

// The share of rows of obs where the support rule above leaves more than one action: where it is
// 0 the constrained policy can only copy the behaviour model's top action, whatever its Q says.
double multi_action_share(const Policy& behavior, const RowMatrixF& obs, double threshold);

// A greedy Q-policy restricted to the actions a behaviour model supports (support_penalty with
// threshold in (0, 1]). action_scores are the Q-values plus the penalty, so top-k ranks the
// supported actions first; probabilities are one-hot on the best supported action (ties to the
// lowest index).
class SupportConstrainedPolicy : public Policy {
 public:
  SupportConstrainedPolicy(std::shared_ptr<const QPolicy> q, std::shared_ptr<const Policy> behavior,
                           double threshold);
  int num_actions() const override { return q_->num_actions(); }
  int obs_dim() const override { return q_->obs_dim(); }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  void action_scores(const RowMatrixF& obs, RowMatrixF& scores) const override;
  std::string name() const override { return "dqn+support"; }
  const std::shared_ptr<const QPolicy>& q_policy() const { return q_; }
  const std::shared_ptr<const Policy>& behavior() const { return behavior_; }
  double threshold() const { return threshold_; }

 private:
  std::shared_ptr<const QPolicy> q_;
  std::shared_ptr<const Policy> behavior_;
  double threshold_;
};

}  // namespace batchirl::rl
