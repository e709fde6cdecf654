// Recording demonstrations: roll a policy out in a simulator and keep every transition with
// Gymnasium's terminated/truncated flags. Episode k starts from reset(seed = S + k).
#pragma once

#include "batchirl/data/dataset.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/rollout.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

// settings.episodes episodes; greedy unless settings.stochastic. The dataset has the env's
// action space; a Box env's actions are recorded as executed (clipped to its bounds).
Dataset collect_episodes(Env& env, const Policy& policy, const RolloutSettings& settings);

}  // namespace batchirl
