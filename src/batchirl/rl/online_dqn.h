// Online Double DQN on a simulator: ε-greedy play into a ring buffer, a QLearner update round
// every train_every steps, periodic greedy evaluation that stops the run once the env's target
// return is confirmed. This trains the experts (thesis §4.5.2) that generate the demonstrations.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/env/env.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/rl/dqn_settings.h"
#include "batchirl/rl/q_learning.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl::rl {

struct EvalPoint {
  int64_t step = 0;
  int episodes = 0;
  double mean = 0.0, std = 0.0;
};

// Training episode e starts from reset(seed + 1e6 + e); evaluation episode k from
// reset(seed + 2e6 + k) (the same start states at every evaluation).
class OnlineDqn {
 public:
  OnlineDqn(Env& env, const OnlineDqnSettings& settings);
  // Restores a checkpoint written by save_checkpoint for the same env and settings (Error if the
  // file is unreadable or does not match).
  static std::unique_ptr<OnlineDqn> resume(Env& env, const OnlineDqnSettings& settings,
                                           const std::filesystem::path& checkpoint);

  // Runs until max_steps env steps, or until the confirmed evaluation reaches the target, or
  // until `until_step` (for tests; -1 = no limit). Returns true if the target was reached.
  bool run(int64_t until_step = -1);
  // Weights, target weights, Adam state, replay (transitions, priorities), RNG states, the env's
  // state mid-episode, counters and the best model so far; written atomically (HDF5).
  void save_checkpoint(const std::filesystem::path& path) const;

  int64_t steps() const { return steps_; }
  int64_t episodes() const { return episodes_; }
  int64_t gradient_steps() const { return grad_steps_; }
  bool solved() const { return solved_; }
  double wall_seconds() const { return wall_seconds_; }
  const std::vector<EvalPoint>& evaluations() const { return evals_; }
  const nn::Network<float>& online_network() const { return learner_.online(); }
  const nn::Network<float>& target_network() const { return learner_.target(); }
  // The greedy policy of the current weights, and of the best evaluated weights (the current
  // ones if there was no evaluation yet). Best = highest confirmed (confirm_episodes) mean, else
  // the highest short-evaluation mean.
  std::shared_ptr<QPolicy> current_policy() const;
  std::shared_ptr<QPolicy> best_policy() const;
  double target_return() const { return target_return_; }

 private:
  void step_once();
  void train_round();
  double epsilon() const;
  void evaluate();

  Env& env_;
  OnlineDqnSettings s_;
  double target_return_;
  int obs_dim_, num_actions_;
  std::optional<nn::Normalizer> norm_;
  QLearner learner_;
  Pcg64 rng_;         // ε-greedy draws
  Transitions ring_;  // indexed by replay slot; observations already normalised
  int64_t steps_ = 0, episodes_ = 0, grad_steps_ = 0;
  double episode_return_ = 0.0;
  bool in_episode_ = false;
  std::vector<double> recent_returns_;  // last 100 training episode returns
  std::vector<EvalPoint> evals_;
  Eigen::VectorXf best_params_;
  double best_score_ = -std::numeric_limits<double>::infinity();
  bool best_confirmed_ = false;
  bool solved_ = false;
  double wall_seconds_ = 0.0;
};

}  // namespace batchirl::rl
