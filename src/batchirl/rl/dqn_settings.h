// Settings of Double DQN (thesis §4.5, hyper-parameters of Table 4.5.3): what the Q-learning core
// needs (QLearningSettings), and what each driver adds: OnlineDqnSettings for training on a
// simulator (the experts), OfflineDqnSettings for a fixed dataset (the batch IRL loop's solver).
// Each is one flat TOML table with the key names below (core/settings.h); an unknown key, such as
// an online key in the IRL loop's [dqn] table, is an error naming it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <vector>

#include "batchirl/core/settings.h"

namespace batchirl::rl {

struct QLearningSettings {
  // --- network and optimiser (thesis Table 4.5.3) ---
  std::vector<int> hidden{128, 128};  // 2 hidden layers of 128, tanh; exactly |A| linear Q outputs
  double lr = 3e-4;                   // Adam
  double adam_eps = 1e-4;
  int batch_size = 64;
  double gamma = 0.99;
  double huber_delta = 1.0;
  // Not in the thesis table; the authors' code (baselines deepq) clipped the gradient norm at 10.
  double grad_clip_norm = 10.0;
  double tau = 0.01;  // Polyak: target ← τ·online + (1 − τ)·target after every gradient step
  // --- replay ---
  bool prioritized = true;  // PER (thesis: Y)
  double per_alpha = 0.6;
  double per_beta0 = 0.9;  // annealed linearly to 1 over the run (max_steps or max_iterations)
  double per_eps = 1e-6;
  // Network init; the replay draws from seed + 17, online ε-greedy from seed + 1.
  uint64_t seed = 0;
};

struct OnlineDqnSettings : QLearningSettings {
  int64_t buffer_capacity = 50000;  // ring buffer of the most recent transitions
  // The thesis gives no values for expert training; these are documented choices.
  int64_t max_steps = 100000;      // environment steps
  int64_t learning_starts = 1000;  // env steps of ε-greedy play before the first update
  int train_every = 1;             // an update round every train_every env steps ...
  int gradient_steps = 1;          // ... of this many gradient steps
  // ε-greedy: linear from eps_start to eps_end over eps_fraction · max_steps, then constant.
  double eps_start = 1.0;
  double eps_end = 0.02;
  double eps_fraction = 0.1;
  // The network sees (s − centre) / half-width of the env's observation Box where it is finite
  // (MountainCar's velocity spans ±0.07), unchanged elsewhere; stored with the model.
  bool normalize_observations = true;
  int64_t eval_every = 5000;   // greedy evaluation of eval_episodes episodes every eval_every steps
  int eval_episodes = 20;      // if its mean reaches target_return, confirm on confirm_episodes
  int confirm_episodes = 100;  // and stop when that mean reaches target_return too
  double target_return = std::numeric_limits<double>::quiet_NaN();  // NaN = env's threshold
  int64_t checkpoint_every = 0;  // 0 = never; else every K env steps
  // Not serialized: set by the caller for one run.
  std::filesystem::path checkpoint_path;  // required if checkpoint_every > 0
  bool quiet = false;                     // no progress line
};

struct OfflineDqnSettings : QLearningSettings {
  int64_t max_iterations = 30000;       // gradient steps (thesis Table 4.5.3)
  double val_loss_target = 1e-2;        // stop once the validation TD loss falls below this
  int64_t val_check_every = 500;        // check interval (the thesis gives none)
  int64_t val_max_transitions = 10000;  // validation subsample (fixed, seeded) to bound its cost
  bool offline_normalize = false;  // thesis: no state normaliser for DQN; true fits one on train
  // 0 = plain Double DQN (the thesis). > 0 = a support constraint in the manner of discrete BCQ
  // (Fujimoto et al. 2019): the argmax of the Double-DQN target and of the greedy policy ranges
  // only over actions a with π_b(a|s) ≥ threshold · max_a' π_b(a'|s), for a behaviour model π_b
  // passed to the solver (in the IRL loop: TRIL's π0). Demonstrations hold the expert's actions
  // only, so without it the target bootstraps from Q-values of actions the data never shows
  // (extrapolation error) — measured here: CartPole-v0 policies of return 9–80 against 200.
  double bcq_threshold = 0.0;
  int64_t checkpoint_every = 0;  // 0 = never; else every K iterations
  // Not serialized: set by the caller for one run.
  std::filesystem::path checkpoint_path;  // required if checkpoint_every > 0
  bool quiet = false;                     // no progress line
};

// Throw Error naming the field if a value is out of range; run after every read. The drivers
// also require a checkpoint_path when checkpoint_every > 0 (a settings file has no path).
void validate(const QLearningSettings& s);
void validate(const OnlineDqnSettings& s);
void validate(const OfflineDqnSettings& s);

// The shared keys, listed once so that the tables cannot drift apart (a later settings struct
// derived from QLearningSettings lists them the same way).
#define BATCHIRL_Q_LEARNING_FIELDS                                                        \
  hidden, lr, adam_eps, batch_size, gamma, huber_delta, grad_clip_norm, tau, prioritized, \
      per_alpha, per_beta0, per_eps, seed

BATCHIRL_SETTINGS(QLearningSettings, BATCHIRL_Q_LEARNING_FIELDS)
BATCHIRL_SETTINGS(OnlineDqnSettings, BATCHIRL_Q_LEARNING_FIELDS, buffer_capacity, max_steps,
                  learning_starts, train_every, gradient_steps, eps_start, eps_end, eps_fraction,
                  normalize_observations, eval_every, eval_episodes, confirm_episodes,
                  target_return, checkpoint_every)
BATCHIRL_SETTINGS(OfflineDqnSettings, BATCHIRL_Q_LEARNING_FIELDS, max_iterations, val_loss_target,
                  val_check_every, val_max_transitions, offline_normalize, bcq_threshold,
                  checkpoint_every)

// A flat TOML file of settings over `base` (missing keys keep base's values); Error naming the
// file and the key.
OnlineDqnSettings load_online_dqn_settings_toml(const std::filesystem::path& path,
                                                const OnlineDqnSettings& base = {});

}  // namespace batchirl::rl
