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
};

// The JSON of `batchirl transfer --json`: mean_return, std_return, normalized_return (and the rest
// of eval's keys), reward, steps, seconds, env, run, seed, features, method, dqn {...}.
// Error (one line) for an unknown reward kind, a run without a reward, a missing --expert file.
nlohmann::json run_transfer(const TransferRunOptions& options);

}  // namespace batchirl
