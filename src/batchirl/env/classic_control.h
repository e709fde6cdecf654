// Shared machinery of the classic-control environments: Gymnasium's seeding (SeedSequence ->
// PCG64, reset() continuing the generator) and the TimeLimit wrapper that gym.make adds (elapsed
// steps, truncated once elapsed >= max_episode_steps). Each env supplies only its dynamics.
#pragma once

#include <optional>

#include "batchirl/env/env.h"

namespace batchirl {

class ClassicControlEnv : public Env {
 public:
  // spec's action space is completed from num_actions if it gave only that (Error if it is not
  // Discrete).
  explicit ClassicControlEnv(EnvSpec spec);

  const EnvSpec& spec() const final { return spec_; }
  void reset(uint64_t seed) final { reset(SeedSequence(seed)); }
  void reset(const SeedSequence& seed) final;
  void reset() final;
  using Env::step;
  // Discrete actions only: a Box action or an index outside [0, num_actions) is an Error.
  StepResult step(ActionView action) final;
  void set_state(std::span<const double> state, int elapsed_steps = 0) final;
  int elapsed_steps() const final { return elapsed_; }

 protected:
  // Draws the start state from rng in Gymnasium's order and sets the observation.
  virtual void draw_start(Pcg64& rng) = 0;
  // The raw env's step (action already checked); truncated is left false.
  virtual StepResult advance(int action) = 0;
  // Sets the internal state (width already checked) and the observation from it.
  virtual void assign_state(std::span<const double> state) = 0;
  // The generator of the last reset (seeded with 0 if none yet), for envs whose step draws
  // (Sepsis-Sim-v2); the classic-control dynamics are deterministic and never call it.
  Pcg64& rng() {
    if (!rng_) rng_.emplace(uint64_t{0});
    return *rng_;
  }

 private:
  EnvSpec spec_;
  std::optional<Pcg64> rng_;
  int elapsed_ = 0;
};

}  // namespace batchirl
