// Recording demonstrations: roll a policy out in a simulator and keep every transition with
// Gymnasium's terminated/truncated flags. Episode k starts from reset(seed = S + k).
#pragma once

#include "batchirl/data/dataset.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/rollout.h"
#include "batchirl/rl/policy.h"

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

}  // namespace batchirl
