#include "batchirl/env/hypercube_nav.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "batchirl/core/error.h"

namespace batchirl {

EnvSpec HypercubeNav::make_spec(std::string id, const HypercubeNavConfig& c) {
  require(c.dim >= 1 && c.grid >= 1 && c.slip >= 0 && c.slip <= 1 && c.obs_noise >= 0 &&
              c.nuisance_dim >= 0 && c.nuisance_jitter >= 0,
          "{}: invalid hypercube config", id);
  EnvSpec s;
  s.id = std::move(id);
  s.obs_dim = c.dim + c.nuisance_dim;
  s.state_dim = c.dim + c.nuisance_dim;
  s.max_episode_steps = kMaxEpisodeSteps;
  s.reward_threshold = 0.0;  // no "solved" return: the metric is the time to goal
  const float inf = std::numeric_limits<float>::infinity();
  // Noise-free positions stay in [0, 1]; noisy or jittered dimensions are unbounded.
  s.obs_low.assign(s.obs_dim, -inf);
  s.obs_high.assign(s.obs_dim, inf);
  if (c.obs_noise == 0) {
    std::fill(s.obs_low.begin(), s.obs_low.begin() + c.dim, 0.0f);
    std::fill(s.obs_high.begin(), s.obs_high.begin() + c.dim, 1.0f);
  }
  s.set_action_space(ActionSpace::discrete(kNumActions));
  return s;
}

HypercubeNav::HypercubeNav(EnvSpec spec, const HypercubeNavConfig& config)
    : ClassicControlEnv(std::move(spec)), config_(config) {
  nuisance_.assign(config_.nuisance_dim, 0.0);
  state_.assign(config_.dim + config_.nuisance_dim, 0.0);
  obs_.assign(state_.size(), 0.0f);
  // No draws before the first reset, so that reset() and reset(0) start alike.
  update_state_and_observation(false);
}

void HypercubeNav::draw_start(Pcg64& rng) {
  count_a_ = count_b_ = 0;
  for (double& u : nuisance_) u = rng.uniform();
  update_state_and_observation();
}

StepResult HypercubeNav::advance(int action) {
  Pcg64& r = rng();
  // The slip draw comes first each step, then (only on a slip) the random action.
  if (config_.slip > 0 && r.uniform() < config_.slip)
    action = static_cast<int>(r.below(kNumActions));
  const int g = config_.grid;
  switch (action) {
    case kRight:
      count_a_ = std::min(g, count_a_ + 1);
      break;
    case kUp:
      if (size_b() > 0) count_b_ = std::min(g, count_b_ + 1);
      break;
    case kLeft:
      count_a_ = std::max(0, count_a_ - 1);
      break;
    default:
      if (size_b() > 0) count_b_ = std::max(0, count_b_ - 1);
      break;
  }
  update_state_and_observation();
  StepResult result;
  result.reward = -1.0;
  result.terminated = at_goal();
  return result;
}

void HypercubeNav::assign_state(std::span<const double> state) {
  // Positions round to the lattice; a group reads from its first coordinate.
  auto count_of = [&](double x) {
    return static_cast<int>(std::clamp(std::lround(x * config_.grid), 0L, long{config_.grid}));
  };
  count_a_ = count_of(state[0]);
  count_b_ = size_b() > 0 ? count_of(state[size_a()]) : 0;
  for (int k = 0; k < config_.nuisance_dim; ++k) nuisance_[k] = state[config_.dim + k];
  update_state_and_observation();
}

void HypercubeNav::update_state_and_observation(bool draw_noise) {
  const double a = static_cast<double>(count_a_) / config_.grid;
  const double b = static_cast<double>(count_b_) / config_.grid;
  const int na = size_a();
  for (int i = 0; i < config_.dim; ++i) state_[i] = i < na ? a : b;
  for (int k = 0; k < config_.nuisance_dim; ++k) state_[config_.dim + k] = nuisance_[k];
  // Observation noise and jitter are drawn only where configured, so the noise-free variants
  // consume no random numbers for observations.
  const double noise = draw_noise ? config_.obs_noise : 0.0;
  const double jitter = draw_noise ? config_.nuisance_jitter : 0.0;
  Pcg64* r = (noise > 0 || (config_.nuisance_dim > 0 && jitter > 0)) ? &rng() : nullptr;
  for (int i = 0; i < config_.dim; ++i)
    obs_[i] = static_cast<float>(state_[i] + (noise > 0 ? noise * r->normal() : 0.0));
  for (int k = 0; k < config_.nuisance_dim; ++k)
    obs_[config_.dim + k] =
        static_cast<float>(nuisance_[k] + (jitter > 0 ? jitter * r->normal() : 0.0));
}

int hypercube_expert_action(const HypercubeNav& env) {
  const int g = env.config().grid;
  const bool has_b = env.config().dim >= 2;
  if (!has_b) return HypercubeNav::kRight;
  if (env.count_a() >= g) return HypercubeNav::kUp;
  if (env.count_b() >= g) return HypercubeNav::kRight;
  return env.count_a() <= env.count_b() ? HypercubeNav::kRight : HypercubeNav::kUp;
}

double normalized_time_to_goal(double mean_steps, double expert_mean_steps) {
  require(expert_mean_steps > 0, "time to goal: the expert's mean steps must be > 0, got {}",
          expert_mean_steps);
  return mean_steps / expert_mean_steps;
}

}  // namespace batchirl
