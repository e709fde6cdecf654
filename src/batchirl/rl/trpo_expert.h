// TRPO experts on an env's true reward (`batchirl expert train` for Box-action envs, or
// `--algo trpo`): the per-environment TRPO settings. Kept apart from rl/expert_preset.h (the
// Double DQN presets) so that the DQN users do not depend on TRPO.
#pragma once

#include <string>

#include "batchirl/rl/trpo.h"

namespace batchirl::rl {

// Reacher-v5: see models/experts/README.md for the run these settings made. Other ids get
// TrpoSettings{} (GMMIL's 2×100 policy, 5000 steps a batch, 100 iterations).
TrpoSettings trpo_expert_preset(const std::string& env_id);

}  // namespace batchirl::rl
