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

// A line of 7 cells for the reward-recovery test (eval/reward_recovery_test.cc): the smallest
// task where a reward must be *learned* to be worth anything. The agent starts in cell 3; action
// 0 moves left, 1 right; stepping off either end (position < 0 or > 6) terminates; truncated
// after 20 steps. The true reward is +1 for each step taken from the goal cells 5 and 6, else 0,
// so the best return, 18, walks right and then oscillates between 5 and 6 (stepping on would fall
// off). Not a survival reward: on a line almost every deterministic policy survives (it turns
// back somewhere; 20 of 20 zero-reward DQNs did), so survival cannot tell a learned reward from
// none. The observation is the one-hot of the cell (all zeros once off the line). Deterministic:
// reset's seed is unused.
class LineEnv final : public Env {
 public:
  static constexpr int kCells = 7;
  static constexpr int kStart = 3;
  static constexpr int kGoal = 5;  // cells >= kGoal pay +1 per step
  static constexpr int kMaxSteps = 20;

  LineEnv() {
    spec_.id = "Line-v0";
    spec_.obs_dim = kCells;
    spec_.state_dim = 1;
    spec_.max_episode_steps = kMaxSteps;
    spec_.reward_threshold = kMaxSteps - (kGoal - kStart);
    spec_.obs_low.assign(kCells, 0.0f);
    spec_.obs_high.assign(kCells, 1.0f);
    spec_.set_action_space(ActionSpace::discrete(2));
    reset();
  }

  const EnvSpec& spec() const override { return spec_; }
  void reset(uint64_t) override { reset(); }
  void reset(const SeedSequence&) override { reset(); }
  void reset() override {
    pos_ = kStart;
    elapsed_ = 0;
    update_observation();
  }
  using Env::step;
  StepResult step(ActionView action) override {
    require(action.is_discrete() && action.index() >= 0 && action.index() < 2,
            "{}: action {} not in [0, 2)", spec_.id, action.describe());
    const double reward = pos_ >= kGoal ? 1.0 : 0.0;
    pos_ += action.index() == 1 ? 1 : -1;
    ++elapsed_;
    update_observation();
    return StepResult{reward, pos_ < 0 || pos_ >= kCells, elapsed_ >= kMaxSteps};
  }

  std::span<const float> observation() const override { return obs_; }
  std::span<const double> state() const override { return std::span<const double>(&state_, 1); }
  void set_state(std::span<const double> state, int elapsed_steps = 0) override {
    require(state.size() == 1, "{}: set_state got {} values, need 1", spec_.id, state.size());
    pos_ = static_cast<int>(state[0]);
    elapsed_ = elapsed_steps;
    update_observation();
  }
  int elapsed_steps() const override { return elapsed_; }

 private:
  void update_observation() {
    obs_.fill(0.0f);
    if (pos_ >= 0 && pos_ < kCells) obs_[static_cast<std::size_t>(pos_)] = 1.0f;
    state_ = pos_;
  }

  EnvSpec spec_;
  int pos_ = kStart;
  double state_ = kStart;
  std::array<float, kCells> obs_{};
  int elapsed_ = 0;
};

}  // namespace batchirl::test_util
