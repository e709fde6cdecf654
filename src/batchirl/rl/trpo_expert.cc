#include "batchirl/rl/trpo_expert.h"

namespace batchirl::rl {

TrpoSettings trpo_expert_preset(const std::string& env_id) {
  TrpoSettings s;
  if (env_id == "Reacher-v5") {
    // 200 iterations of 5000 steps (100 episodes of 50) = 1M steps.
    s.iterations = 200;
    s.batch_steps = 5000;
    s.gamma = 0.99;
    s.lam = 0.97;
    s.max_kl = 0.02;
  }
  return s;
}

}  // namespace batchirl::rl
