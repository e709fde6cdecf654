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
  } else if (env_id == "LunarLander-v3") {
    // RL-Zoo's DQN hyperparameters for LunarLander where they carry over (lr 6.3e-4, batch 128,
    // ε → 0.1 over 12%), with a longer run and more warm-up for batchirl's 2 × 128 network. The
    // observation is already of unit scale: dividing by the Box's half-widths (±10 velocities)
    // shrank it and the run stalled near −50. The target is above Gymnasium's 200, so that the
    // best confirmed weights of the whole run are kept (the protocol's experts play above 200).
    s.normalize_observations = false;
    s.target_return = 260.0;
    s.max_steps = 600000;
    s.learning_starts = 10000;
    s.lr = 6.3e-4;
    s.batch_size = 128;
    s.buffer_capacity = 100000;
    s.eps_fraction = 0.12;
    s.eps_end = 0.1;
    s.train_every = 2;
    s.eval_every = 10000;
  }
  return s;
}

}  // namespace batchirl::rl
