#include "batchirl/env/classic_control.h"

#include "batchirl/core/error.h"

namespace batchirl {

ClassicControlEnv::ClassicControlEnv(EnvSpec spec) : spec_(std::move(spec)) {
  spec_.complete_action_space();
  require(spec_.action_space.is_discrete(),
          "{}: classic-control envs are Discrete, the spec has {}", spec_.id,
          spec_.action_space.describe());
}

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

namespace {

// Out of line so that step() keeps the frame and register use it had with an int argument.
[[noreturn, gnu::noinline, gnu::cold]] void reject_action(const EnvSpec& spec, ActionView action) {
  if (!action.is_discrete()) {
    fail("{}: got the Box action {}, the action space is {}", spec.id, action.describe(),
         spec.action_space.describe());
  }
  fail("{}: action {} is out of range [0, {})", spec.id, action.index(), spec.num_actions);
}

}  // namespace

StepResult ClassicControlEnv::step(ActionView action) {
  if (!action.is_discrete() || action.index() < 0 || action.index() >= spec_.num_actions)
      [[unlikely]] {
    reject_action(spec_, action);
  }
  StepResult result = advance(action.index());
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
