// The online Double DQN settings that train each env's expert (`batchirl expert train`), also the
// learner of `batchirl transfer`.
#pragma once

#include <string>

#include "batchirl/rl/dqn_settings.h"

namespace batchirl::cli {

rl::OnlineDqnSettings expert_preset(const std::string& env_id);

}  // namespace batchirl::cli
