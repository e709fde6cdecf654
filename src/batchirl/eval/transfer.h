// Reward transfer: does a learned reward r(s,a) = wᵀφ(s,a) teach a policy the task? A policy is
// trained *in the simulator* with online Double DQN (rl/online_dqn.h) on r alone — the env's own
// reward is never seen by the learner; termination and truncation still come from the simulator —
// and is then evaluated on the true return by the one evaluation path (eval/evaluate.h: the
// expert and a random policy on the same start states, normalised return). A random unit w with
// the same φ, or a constant reward, are the controls: they show how much of a transfer result is
// the task (surviving in CartPole is rewarded by any positive constant) rather than the reward.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batchirl/env/env.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/rl/dqn_settings.h"
#include "batchirl/rl/online_dqn.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

// An Env decorator: everything is forwarded to the wrapped env except StepResult::reward, which
// becomes wᵀφ(s,a) of the observation before the step and the action (terminated/truncated are
// the wrapped env's). The wrapped env must outlive it.
class RewardEnv : public Env {
 public:
  // Error if φ does not fit the env (obs dim, actions) or w does not fit φ.
  RewardEnv(Env& env, std::shared_ptr<const FeatureMap> phi, Eigen::VectorXd w);

  const EnvSpec& spec() const override { return env_.spec(); }
  void reset(uint64_t seed) override { env_.reset(seed); }
  void reset(const SeedSequence& seed) override { env_.reset(seed); }
  void reset() override { env_.reset(); }
  using Env::step;
  StepResult step(ActionView action) override;
  std::span<const float> observation() const override { return env_.observation(); }
  std::span<const double> state() const override { return env_.state(); }
  void set_state(std::span<const double> state, int elapsed_steps = 0) override {
    env_.set_state(state, elapsed_steps);
  }
  int elapsed_steps() const override { return env_.elapsed_steps(); }

  // r(s,a) = wᵀφ(s,a) for one observation.
  double reward(std::span<const float> obs, int action) const;
  const FeatureMap& features() const { return *phi_; }

 private:
  Env& env_;
  std::shared_ptr<const FeatureMap> phi_;
  Eigen::VectorXd w_;
  mutable RowMatrixF obs_;
  mutable RowMatrixD out_;
};

// φ(s,a) = [1] for every state and action: with w = [0] the `zero` control, with w = [1]
// CartPole's own reward (+1 per step).
class ConstantFeatures : public FeatureMap {
 public:
  ConstantFeatures(int obs_dim, int num_actions) : obs_dim_(obs_dim), num_actions_(num_actions) {}
  int dim() const override { return 1; }
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override;
  std::string name() const override { return "constant"; }

 private:
  int obs_dim_, num_actions_;
};

// A unit vector drawn uniformly on the sphere in R^dim (normalised standard normals), seeded.
Eigen::VectorXd random_unit_weights(int dim, uint64_t seed);

struct TransferSettings {
  // The learner's settings (the caller starts from the env's expert preset). transfer() turns
  // the online DQN's stopping rule off (target_return = +inf) and never checkpoints; see there.
  rl::OnlineDqnSettings dqn;
  EvalSettings eval;  // the true-return evaluation of the trained policy
};

struct TransferResult {
  EvalResult eval;  // true return of the trained policy, the expert and random
  std::shared_ptr<const Policy> policy;
  int64_t steps = 0, episodes = 0, gradient_steps = 0;  // the online DQN's own counters
  bool solved = false;         // whether its stopping rule fired (never: it is switched off)
  double train_seconds = 0.0;  // the online DQN alone
  // The online DQN's greedy evaluations, in the learned reward (what chose the weights).
  std::vector<rl::EvalPoint> learned_evaluations;
};

// Trains on `env` with reward wᵀφ and evaluates on env's true reward. expert may be null.
TransferResult transfer(Env& env, std::shared_ptr<const FeatureMap> phi, const Eigen::VectorXd& w,
                        const Policy* expert, const TransferSettings& settings);

// to_json(eval) plus the online DQN's summary under "dqn".
nlohmann::json to_json(const TransferResult& result);

}  // namespace batchirl
