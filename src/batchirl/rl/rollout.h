// Rolling a policy out in a simulator: the episode loop under evaluation (eval/), online expert
// training and demonstration collection. It sits in rl/ so that online Double DQN can use it
// without depending upward on eval/. Every batch learning stage is simulator-free.
// Episode k of a run with seed S starts from reset(seed = S + k), so a Python run with
// env.reset(seed=S+k) sees the same start states.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "batchirl/env/env.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

struct RolloutSettings {
  int episodes = 100;
  uint64_t seed = 0;
  // false: act greedily (argmax of π(·|s), ties to the lowest index); true: sample from π(·|s)
  // with a Pcg64 seeded from `seed`. Greedy is the default for evaluation and demonstrations.
  bool stochastic = false;
  // A MixturePolicy picks one component per episode with probability λ_j (Abbeel & Ng), drawn
  // from a Pcg64 seeded from `seed` + 1e9 so the start states do not depend on it.
  bool mixture_per_episode = true;
  // Seed of the actor's draws when set; default `seed`. Pcg64(seed) replays the stream of
  // episode 0's reset(seed), so a sampling actor's first draws are the ones that made that start
  // state: the default stays because every recorded output was made with it, but new callers
  // whose actions must not depend on the start (the sepsis clinician's cohorts, where the first
  // draw decides diabetes) set this apart.
  std::optional<uint64_t> action_seed;
  // When set, each episode's discounted return Σ_t γ^t r_t (t from 0) is recorded too
  // (ReturnStats::discounted), from the same steps as the return.
  std::optional<double> gamma;
  // The policy sees env.state() (as float) instead of the observation: an expert that knows what
  // the observations hide (the navigation task's hand-crafted expert under observation noise, as
  // collect_episodes' PolicyInput::kState records it). Its obs_dim must be the env's state_dim.
  bool act_on_state = false;
};

struct ReturnStats {
  std::vector<double> returns;
  std::vector<int> lengths;
  double mean = 0.0;
  double std = 0.0;  // population standard deviation over episodes (numpy's default ddof=0)
  std::vector<double> discounted;  // per episode, with RolloutSettings::gamma (else empty)
};

// Error (prefixed by who) unless policy fits env: the same observation width and action space
// kind and size (a Box policy's bounds may differ from the env's).
void require_policy_fits(const Policy& policy, const EnvSpec& env, const std::string& who);

// The actions of one rollout, one observation at a time. Discrete: argmax of π(·|s) (ties to the
// lowest index) or, stochastic, sample_index on one uniform draw per step: exactly the rule and
// the draws every recorded output was made with. Box: policy.act() (its greedy action, or a draw)
// clipped to the env's bounds, as Stable-Baselines3 does, since a Gaussian's draws are
// unbounded. Draws come from a Pcg64 seeded with seed.
class RolloutActor {
 public:
  RolloutActor(const EnvSpec& env, bool stochastic, uint64_t seed);
  // The action for observation (valid until the next call).
  ActionView choose(const Policy& policy, std::span<const float> observation);

 private:
  ActionSpace space_;
  bool stochastic_;
  Pcg64 rng_;
  RowMatrixF obs_, probs_;
  ActionBatch batch_;
};

// Box envs are acted in through policy.act() (see RolloutActor), discrete ones as always.
ReturnStats rollout_returns(Env& env, const Policy& policy, const RolloutSettings& settings);

// Summary of a vector of returns.
ReturnStats summarize_returns(std::vector<double> returns, std::vector<int> lengths);

// (R - R_random) / (R_expert - R_random); throws Error if the expert is not better than random.
double normalized_return(double value, double random_value, double expert_value);

}  // namespace batchirl
