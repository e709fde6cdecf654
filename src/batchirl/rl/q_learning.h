// The Q-learning core that Double DQN's drivers share (online_dqn.h, offline_dqn.h): TD targets
// and one gradient update — a minibatch from replay → forward → Huber TD loss with importance
// weights → gradient → global-norm clip → Adam → Polyak target. The target rule is a parameter,
// so variants that differ only in their targets (soft Q-learning, χ²) can reuse the update.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "batchirl/core/types.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/dqn_settings.h"
#include "batchirl/rl/replay.h"

namespace batchirl::rl {

// Transitions a learner trains on, row i = replay slot i (the offline train split, or the online
// ring buffer). Observations are as the network sees them (already normalised).
struct Transitions {
  RowMatrixF obs, next_obs;
  std::vector<int> actions;
  std::vector<float> rewards;
  std::vector<uint8_t> terminated;  // 1 = no bootstrap; truncated transitions have 0
  // Empty, or n x |A|: the support penalty at s' (q_policy.h: 0 or kUnsupportedPenalty).
  RowMatrixF next_penalty;

  Eigen::Index size() const { return obs.rows(); }
  void resize(Eigen::Index n, int obs_dim);  // next_penalty stays as it is
};

// y_b = r_b + γ·(1 − terminated_b)·q_target_next(b, argmax_a q_online_next(b, a)). Bootstrapping
// stops only on termination: a truncated (time-limit) transition still bootstraps.
void double_dqn_targets(const RowMatrixF& q_online_next, const RowMatrixF& q_target_next,
                        std::span<const float> rewards, std::span<const uint8_t> terminated,
                        double gamma, Eigen::VectorXf& targets);

// How TD targets come from the next-state Q-values of both networks (same arguments as
// double_dqn_targets, the default). q_online_next already carries the support penalty.
using TargetRule =
    std::function<void(const RowMatrixF& q_online_next, const RowMatrixF& q_target_next,
                       std::span<const float> rewards, std::span<const uint8_t> terminated,
                       double gamma, Eigen::VectorXf& targets)>;

// Minibatch buffers of one update, reused between steps (defined in the .cc).
struct UpdateWorkspace;

// Online and target networks, Adam and the replay over one set of slots. Everything is seeded
// from settings.seed (the network from seed, the replay from seed + 17), so two learners built
// alike train bit-identically.
class QLearner {
 public:
  // replay_capacity slots; PER's β anneals from per_beta0 to 1 over beta_steps (the run length).
  QLearner(int obs_dim, int num_actions, const QLearningSettings& settings,
           std::size_t replay_capacity, int64_t beta_steps, TargetRule rule = double_dqn_targets);
  ~QLearner();
  QLearner(const QLearner&) = delete;
  QLearner& operator=(const QLearner&) = delete;

  // One gradient step on a minibatch drawn from replay() over `data` (its rows are the slots);
  // `step` drives PER's β. Updates the sampled priorities and returns the weighted Huber loss.
  // Allocates nothing but the replay's sample once warm.
  double update(const Transitions& data, int64_t step);
  // Mean (unweighted) Huber TD loss over all of `data` with the current networks; NaN if empty.
  double td_loss(const Transitions& data) const;

  const QLearningSettings& settings() const { return s_; }
  Replay& replay() { return *replay_; }
  const Replay& replay() const { return *replay_; }
  nn::Network<float>& online() { return online_; }
  const nn::Network<float>& online() const { return online_; }
  nn::Network<float>& target() { return target_; }
  const nn::Network<float>& target() const { return target_; }
  nn::Adam<float>& adam() { return adam_; }
  const nn::Adam<float>& adam() const { return adam_; }

 private:
  QLearningSettings s_;
  TargetRule rule_;
  nn::Network<float> online_, target_;
  nn::Adam<float> adam_;
  std::unique_ptr<Replay> replay_;
  std::unique_ptr<UpdateWorkspace> ws_;
};

}  // namespace batchirl::rl
