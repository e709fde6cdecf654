#include "batchirl/env/classic_control.h"

#include "batchirl/core/error.h"

namespace batchirl {

void ClassicControlEnv::reset(const SeedSequence& seed) {
  rng_.emplace(seed);
  reset();
}

void ClassicControlEnv::reset() {
  // Gymnasium draws OS entropy when no seed was ever given; batchirl stays reproducible instead.
  if (!rng_) rng_.emplace(uint64_t{0});
  elapsed_ = 0;
  draw_start(*rng_);
}

StepResult ClassicControlEnv::step(int action) {
  if (action < 0 || action >= spec_.num_actions) {
    fail("{}: action {} is out of range [0, {})", spec_.id, action, spec_.num_actions);
  }
  StepResult result = advance(action);
  ++elapsed_;
  result.truncated = spec_.max_episode_steps > 0 && elapsed_ >= spec_.max_episode_steps;
  return result;
}

void ClassicControlEnv::set_state(std::span<const double> state, int elapsed_steps) {
  require(static_cast<int>(state.size()) == spec_.state_dim, "{}: set_state got {} values, need {}",
          spec_.id, state.size(), spec_.state_dim);
  require(elapsed_steps >= 0, "{}: set_state: elapsed_steps {} is negative", spec_.id,
          elapsed_steps);
  elapsed_ = elapsed_steps;
  assign_state(state);
}

}  // namespace batchirl
