// Hand-written policies for tests (header-only; not part of the library).
#pragma once

#include <string>

#include "batchirl/rl/policy.h"

namespace batchirl::test_util {

// CartPole "push toward the pole's lean": right (1) when θ + 0.5·θ̇ > 0. Balances CartPole-v0 for
// the full 200 steps from Gymnasium's start states: a known-good demonstrator.
class LeanCartPolePolicy : public Policy {
 public:
  int num_actions() const override { return 2; }
  int obs_dim() const override { return 4; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.setZero(obs.rows(), 2);
    for (Eigen::Index i = 0; i < obs.rows(); ++i)
      probs(i, obs(i, 2) + 0.5f * obs(i, 3) > 0 ? 1 : 0) = 1;
  }
  std::string name() const override { return "lean"; }
};

}  // namespace batchirl::test_util
