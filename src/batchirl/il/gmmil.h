// Generative Moment Matching Imitation Learning (Kim & Park, AAAI 2018; thesis ch. 5, Algo. 6):
// TRPO (rl/trpo.h) on the MMD reward of il/mmd_reward.h, one TRPO step per iteration as the
// authors' code does, in a simulator, from expert demonstrations alone (the env's own reward is
// only logged). run_gmmil writes a run directory like `batchirl irl`'s:
//   config.toml   every setting as run (the seed and iteration count copied into the TRPO and MMD
//                 tables, the reward sign resolved)
//   log.txt       one line per iteration (MMD², σ_π, true return, KL) and the evaluation
//   policies/gmmil.h5  the final TRPO policy (rl/trpo_policy.h; `batchirl eval --model`)
//   result.json   per-iteration history, the final evaluation (true return; for a HypercubeNav
//                 env the time to goal normalised by the expert's), final_policy {"kind": "file"}
//   checkpoint.h5 every checkpoint_every iterations and after the last: the trainer's whole state
//                 (rl/trpo.h write_state), the reward's (calls, σ_π, last MMD²) and the history,
//                 so that resume continues bit-identically (a longer run may resume a shorter one)
// each written atomically, result.json last (its presence marks a finished run).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "batchirl/core/settings.h"
#include "batchirl/data/dataset.h"
#include "batchirl/il/mmd_reward.h"
#include "batchirl/rl/trpo.h"

namespace batchirl::il {

// Which side of 0 the squashed reward lies on (MmdRewardSettings::favor_zero_expert_reward).
// auto: favour zero (r' ≤ 0, so ending an episode early pays) for tasks whose episodes end on
// success — MountainCar, Acrobot and HypercubeNav, as Ho's classic-control pipeline sets it —
// and r' ≥ 0 otherwise.
enum class RewardSign { kAuto, kFavorZero, kPositive };
BATCHIRL_ENUM(RewardSign, {RewardSign::kAuto, "auto"}, {RewardSign::kFavorZero, "favor_zero"},
              {RewardSign::kPositive, "positive"})

struct GmmilSettings {
  int iterations = 300;
  uint64_t seed = 0;
  RewardSign reward_sign = RewardSign::kAuto;
  int eval_episodes = 50;       // of the final policy on the env's reward (the pipeline's 50)
  bool eval_stochastic = true;  // sample from π in the evaluation (as trained), else greedy
  bool quiet = false;
  int checkpoint_every = 10;  // iterations; 0 = no checkpoints
  rl::TrpoSettings trpo{};
  MmdRewardSettings mmd{};
};
BATCHIRL_SETTINGS(GmmilSettings, iterations, seed, reward_sign, eval_episodes, eval_stochastic,
                  quiet, checkpoint_every, trpo, mmd)
void validate(const GmmilSettings& s);

// The settings of a TOML file (unknown keys, types and ranges checked; Error naming the file).
GmmilSettings load_gmmil_config(const std::filesystem::path& path);
// The settings as run (what config.toml records): one seed and one iteration count for every
// part, the reward sign resolved for env_id; Error if any table is invalid.
GmmilSettings gmmil_settings_as_run(const GmmilSettings& settings, const std::string& env_id);
// True where auto means favour zero (see RewardSign).
bool episodes_end_on_success(const std::string& env_id);

struct GmmilRunSummary {
  int iterations = 0;
  double final_mmd2 = 0;
  double eval_mean_return = 0;
  // HypercubeNav only (NaN otherwise): mean steps to goal / the expert's on the same seeds.
  double normalized_time_to_goal = 0;
  double reached_fraction = 0;
  double seconds = 0;
  std::filesystem::path policy_path;
};

// GMMIL on env_id from the demonstrations in expert (data_path for messages and config.toml).
// Error, before anything is written, for an unknown env id or data whose observation width or
// action space does not fit the env; Error if out_dir is locked by another batchirl process.
// resume: continue from out_dir/checkpoint.h5 if there is one (Error if it was written with other
// settings, the run length aside), else start afresh.
GmmilRunSummary run_gmmil(const std::string& env_id, const Dataset& expert,
                          const std::string& data_path, const GmmilSettings& settings,
                          const std::filesystem::path& out_dir, bool resume = false);

}  // namespace batchirl::il
