#include "batchirl/rl/expert_preset.h"

namespace batchirl::rl {

OnlineDqnSettings expert_preset(const std::string& env_id) {
  OnlineDqnSettings s;
  s.checkpoint_every = 10000;
  if (env_id == "CartPole-v0" || env_id == "CartPole-v1") {
    s.max_steps = env_id == "CartPole-v0" ? 60000 : 150000;
    s.learning_starts = 1000;
    s.lr = 1e-3;
    s.eps_fraction = 0.2;
    s.eps_end = 0.02;
    s.eval_every = 2500;
  } else if (env_id == "MountainCar-v0") {
    // Sparse reward: a longer run, more exploration at the end, a larger step size.
    s.max_steps = 250000;
    s.learning_starts = 1000;
    s.lr = 1e-3;
    s.eps_fraction = 0.3;
    s.eps_end = 0.07;
    s.train_every = 4;
    s.gradient_steps = 2;
    s.eval_every = 5000;
  } else if (env_id == "Acrobot-v1") {
    s.max_steps = 150000;
    s.learning_starts = 1000;
    s.lr = 1e-3;
    s.eps_fraction = 0.15;
    s.eps_end = 0.05;
    s.train_every = 2;
    s.eval_every = 5000;
  }
  return s;
}

}  // namespace batchirl::rl
