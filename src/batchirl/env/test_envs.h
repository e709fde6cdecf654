// Environments for tests only (header-only; not registered, not part of the library).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include "batchirl/core/error.h"
#include "batchirl/env/env.h"

namespace batchirl::test_util {

// A 1-D point mass pushed by a force in [-1, 1]: the smallest env with Box actions, proving the
// continuous path until a real one (Reacher) exists. State (x, v), observation the same in
// float32; each step v += dt·clip(force), x += dt·v; reward −|x|; x₀ ~ U(−1, 1), v₀ = 0; no
// termination, truncated after 50 steps. Like Gymnasium's MountainCarContinuous it clips the
// force itself; a wrong-length, non-finite or discrete action is an Error.
class PointMassEnv final : public Env {
 public:
  static constexpr double kDt = 0.1;
  static constexpr int kMaxSteps = 50;

  PointMassEnv() {
    spec_.id = "PointMass-v0";
    spec_.obs_dim = 2;
    spec_.state_dim = 2;
    spec_.max_episode_steps = kMaxSteps;
    const float inf = std::numeric_limits<float>::infinity();
    spec_.obs_low = {-inf, -inf};
    spec_.obs_high = {inf, inf};
    spec_.set_action_space(ActionSpace::box(1, -1, 1));
    update_observation();
  }

  const EnvSpec& spec() const override { return spec_; }
  void reset(uint64_t seed) override { reset(SeedSequence(seed)); }
  void reset(const SeedSequence& seed) override {
    rng_.emplace(seed);
    reset();
  }
  void reset() override {
    if (!rng_) rng_.emplace(uint64_t{0});
    state_ = {rng_->uniform(-1.0, 1.0), 0.0};
    elapsed_ = 0;
    update_observation();
  }
  using Env::step;
  StepResult step(ActionView action) override {
    require(
        !action.is_discrete() && action.values().size() == 1 && std::isfinite(action.values()[0]),
        "{}: action {} is not one finite force", spec_.id, action.describe());
    const double force = std::clamp(static_cast<double>(action.values()[0]), -1.0, 1.0);
    state_[1] += kDt * force;
    state_[0] += kDt * state_[1];
    update_observation();
    ++elapsed_;
    return StepResult{-std::abs(state_[0]), false, elapsed_ >= kMaxSteps};
  }

  std::span<const float> observation() const override { return obs_; }
  std::span<const double> state() const override { return state_; }
  void set_state(std::span<const double> state, int elapsed_steps = 0) override {
    require(state.size() == 2, "{}: set_state got {} values, need 2", spec_.id, state.size());
    std::copy(state.begin(), state.end(), state_.begin());
    elapsed_ = elapsed_steps;
    update_observation();
  }
  int elapsed_steps() const override { return elapsed_; }

 private:
  void update_observation() {
    for (int i = 0; i < 2; ++i) obs_[i] = static_cast<float>(state_[i]);
  }

  EnvSpec spec_;
  std::optional<Pcg64> rng_;
  std::array<double, 2> state_{};
  std::array<float, 2> obs_{};
  int elapsed_ = 0;
};

}  // namespace batchirl::test_util
