// The environment interface: Gymnasium's reset/step semantics with terminated and truncated kept
// apart (bootstrapping depends on it). Observations are float32, as Gymnasium returns them; the
// internal state stays float64 and is never rebuilt from the observation.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/action_space.h"
#include "batchirl/core/rng.h"

namespace batchirl {

struct EnvSpec {
  std::string id;                        // Gymnasium id, e.g. "CartPole-v0"
  int obs_dim = 0;                       // length of the float32 observation
  int state_dim = 0;                     // length of the internal float64 state
  int num_actions = 0;                   // n of a Discrete(n) action_space; 0 for a Box
  int max_episode_steps = 0;             // TimeLimit; 0 = none
  double reward_threshold = 0.0;         // Gymnasium's "solved" mean return
  std::vector<float> obs_low, obs_high;  // observation Box
  // Last, so that specs written field by field before it existed still compile. num_actions
  // stays beside it because most code only ever needs the discrete count.
  ActionSpace action_space;

  // Sets action_space and num_actions together (num_actions = the n of a Discrete, 0 for a Box).
  void set_action_space(ActionSpace space);
  // For a spec that gave only num_actions (action_space still the Discrete(0) placeholder):
  // action_space becomes Discrete(num_actions). Then Error unless the two agree.
  void complete_action_space();
};

struct StepResult {
  double reward = 0.0;
  bool terminated = false;  // the MDP reached a terminal state (no bootstrap)
  bool truncated = false;   // the time limit ended the episode (bootstrap)
};

class Env {
 public:
  virtual ~Env() = default;
  // How many Env objects this process has constructed (copies included). Batch-only stages are
  // tested against it: a learner that never creates a simulator leaves it unchanged.
  static int64_t instances_created() { return created_.load(std::memory_order_relaxed); }
  virtual const EnvSpec& spec() const = 0;

  // reset(seed=seed): new generator from SeedSequence(seed), then the start state, as Gymnasium.
  virtual void reset(uint64_t seed) = 0;
  // The same for any SeedSequence, e.g. SeedSequence::from_decimal for seeds beyond 64 bits.
  virtual void reset(const SeedSequence& seed) = 0;
  // reset() without a seed: continues the existing generator (seeded with 0 if none yet).
  virtual void reset() = 0;
  // One step of the dynamics plus the time limit. The action must be of spec().action_space's
  // kind, and a Discrete index in [0, num_actions), else Error (a Box env says what it does with
  // values outside its bounds). Stepping on after termination or truncation is allowed (the
  // dynamics just continue).
  virtual StepResult step(ActionView action) = 0;
  // step(ActionView::discrete(action)), for discrete envs. Derived classes that override step()
  // add `using Env::step;` so that this overload stays visible on them.
  StepResult step(int action) { return step(ActionView::discrete(action)); }

  // The current observation (float32, obs_dim values).
  virtual std::span<const float> observation() const = 0;
  // The internal float64 state (state_dim values), and setting it (resets the step counter's
  // meaning to "elapsed_steps" as given), for replaying reference rows.
  virtual std::span<const double> state() const = 0;
  virtual void set_state(std::span<const double> state, int elapsed_steps = 0) = 0;
  virtual int elapsed_steps() const = 0;

 protected:
  Env() { created_.fetch_add(1, std::memory_order_relaxed); }
  Env(const Env&) { created_.fetch_add(1, std::memory_order_relaxed); }
  Env& operator=(const Env&) = default;

 private:
  static inline std::atomic<int64_t> created_{0};
};

// Creates an environment by Gymnasium id; throws Error listing the known ids if unknown.
std::unique_ptr<Env> make_env(const std::string& id);
// The registered ids, in a stable order.
std::vector<std::string> env_ids();
// The spec of an id without creating the environment.
EnvSpec env_spec(const std::string& id);

}  // namespace batchirl
