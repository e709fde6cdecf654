// The uniformly random policy of a Box action space, as Gymnasium's action_space.sample() for a
// bounded Box: each value ~ U(low, high), independently. The Box counterpart of RandomPolicy
// (rl/policy.h), the "random" baseline of `batchirl eval` and `env rollout --policy random`.
#pragma once

#include <memory>
#include <string>

#include "batchirl/rl/policy.h"

namespace batchirl {

class RandomBoxPolicy : public Policy {
 public:
  // Error unless space is a Box with finite bounds.
  RandomBoxPolicy(int obs_dim, ActionSpace space);
  int num_actions() const override { return 0; }
  int obs_dim() const override { return obs_dim_; }
  ActionSpace action_space() const override { return space_; }
  // Error: a Box policy has no probability table.
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  // With rng: low + (high − low)·u per value (row by row, dimension by dimension). Greedy (no
  // rng): the centre of the Box.
  void act(const RowMatrixF& obs, Pcg64* rng, ActionBatch& actions) const override;
  // −Σ log(high − low) inside the Box, −inf outside.
  void log_prob(const RowMatrixF& obs, const ActionBatch& actions,
                std::vector<double>& out) const override;
  std::string name() const override { return "random"; }

 private:
  int obs_dim_;
  ActionSpace space_;
};

// RandomPolicy for a Discrete space, RandomBoxPolicy for a Box.
std::shared_ptr<Policy> make_random_policy(int obs_dim, const ActionSpace& space);
// Either of the two.
bool is_random_policy(const Policy& policy);

}  // namespace batchirl
