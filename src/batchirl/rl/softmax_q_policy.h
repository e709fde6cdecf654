// The Boltzmann (softmax) policy over a Q-network, π(a|s) = softmax(Q(s,·)/τ): the stochastic
// expert of the strict-batch protocol (IQ-Learn's experts act by a ~ softmax(Q/α)), used by
// `batchirl demos --policy softmax --tau T`. As τ → 0 it becomes the greedy QPolicy (ties share
// the mass where greedy takes the lowest index).
#pragma once

#include <memory>
#include <string>

#include "batchirl/rl/q_policy.h"

namespace batchirl::rl {

// Where recorders put a softmax expert's action draws: seed + this, a stream apart from the
// reset seeds seed + k (`batchirl demos`, the grid's [demos]).
inline constexpr uint64_t kSoftmaxActionSeedOffset = 3'000'000'000ULL;

class SoftmaxQPolicy : public Policy {
 public:
  // Error unless tau is finite and > 0.
  SoftmaxQPolicy(std::shared_ptr<const QPolicy> q, double tau);
  int num_actions() const override { return q_->num_actions(); }
  int obs_dim() const override { return q_->obs_dim(); }
  // exp((Q_a − max Q)/τ) / Σ_b exp((Q_b − max Q)/τ), in double, then float.
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  // The Q-values (top-k ranks actions as the greedy policy does).
  void action_scores(const RowMatrixF& obs, RowMatrixF& scores) const override;
  std::string name() const override { return "dqn-softmax"; }
  double tau() const { return tau_; }
  const std::shared_ptr<const QPolicy>& q_policy() const { return q_; }

 private:
  std::shared_ptr<const QPolicy> q_;
  double tau_;
};

}  // namespace batchirl::rl
