// `batchirl transfer`: a run's learned reward (methods/run_reward.h), a random unit w with the
// same φ, or a zero reward → an online Double DQN trained on it in the simulator → the true-return
// evaluation (eval/transfer.h). The CLI passes the env's expert preset as the DQN's settings.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/eval/transfer.h"

namespace batchirl {

struct TransferRunOptions {
  std::string env_id;
  std::filesystem::path run_dir;
  std::string reward = "learned";  // learned | random | zero
  // The online DQN (seed set from `seed`) and the evaluation (episodes; its seed is `seed` too).
  rl::OnlineDqnSettings dqn;
  int episodes = 100;
  uint64_t seed = 0;
  // Expert for the normalised return; empty = models/experts/ID/model.h5 if it exists.
  std::string expert;
  // Rescale r = wᵀφ by 1 / mean |r| over the run's batch (the (s, a) pairs its method saw: the
  // first data_episodes episodes of result.json's `data`, less the test episodes). A positive factor changes no optimal policy, but the learner's settings (the expert
  // presets) are tuned for |r| ≈ 1: measured on CartPole-v0, an all-positive learned w (mean
  // r ≈ 3.9) trained a policy worse than random (9.4) and the same w rescaled reached 200. The
  // random control is rescaled the same way; zero has nothing to scale.
  bool normalize_scale = true;
};

// The JSON of `batchirl transfer --json`: mean_return, std_return, normalized_return (and the rest
// of eval's keys), reward, reward_scale (the factor applied; 1 without normalize_scale), steps,
// seconds, env, run, seed, features, method, dqn {...}.
// Error (one line) for an unknown reward kind, a run without a reward, a missing --expert file, or
// (normalize_scale) a run whose dataset is gone.
nlohmann::json run_transfer(const TransferRunOptions& options);

}  // namespace batchirl
