// Recording demonstrations: roll a policy out in a simulator and keep every transition with
// Gymnasium's terminated/truncated flags. Episode k starts from reset(seed = S + k).
#pragma once

#include <cstdint>
#include <vector>

#include "batchirl/data/dataset.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/policy.h"
#include "batchirl/rl/rollout.h"

namespace batchirl {

// What the recording policy sees at each step. The dataset always records observations.
enum class PolicyInput {
  kObservation,  // env.observation(): the policy's obs_dim is the env's obs_dim
  // env.state() as float: a behaviour policy that knows what the data will not record (the
  // sepsis clinician sees the hidden diabetes flag); its obs_dim is the env's state_dim.
  kState,
};

// settings.episodes episodes; greedy unless settings.stochastic. The dataset has the env's
// action space; a Box env's actions are recorded as executed (clipped to its bounds).
Dataset collect_episodes(Env& env, const Policy& policy, const RolloutSettings& settings,
                         PolicyInput input = PolicyInput::kObservation);

struct FilteredEpisodes {
  Dataset data;                       // the kept episodes, in the order they were run
  std::vector<uint64_t> reset_seeds;  // reset seed of each kept episode
  int attempts = 0;                   // episodes run
};

// Keeps only episodes whose undiscounted return is >= min_return ("at the expert's level"): runs
// episode k from reset(seed + k), k = 0, 1, ..., with one stream of action draws, until
// settings.episodes are kept or max_attempts were run. Fewer kept than asked is not an error
// here: the caller reads data.num_episodes(). With min_return = -inf it is collect_episodes.
// Error if max_attempts < settings.episodes or min_return is NaN.
FilteredEpisodes collect_episodes_with_return(Env& env, const Policy& policy,
                                              const RolloutSettings& settings, double min_return,
                                              int max_attempts,
                                              PolicyInput input = PolicyInput::kObservation);

}  // namespace batchirl
