// The online Double DQN settings that train each env's expert (`batchirl expert train`), also the
// learner of reward transfer (`batchirl transfer` and grids' [transfer] table). Here, below the
// cli and exp layers, so that both can use it.
#pragma once

#include <string>

#include "batchirl/rl/dqn_settings.h"

namespace batchirl::rl {

// Per-environment settings (the thesis gives none for its experts; these train each to its
// Gymnasium threshold within minutes on one core). Unknown ids get OnlineDqnSettings{} with
// checkpoint_every 10000.
OnlineDqnSettings expert_preset(const std::string& env_id);

}  // namespace batchirl::rl
