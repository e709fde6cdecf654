#include "batchirl/eval/collect.h"

#include <cmath>
#include <limits>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl {

namespace {

// Episodes k = 0, 1, ... from reset(seed + k) with one actor (one stream of action draws) until
// `wanted` are kept or `attempts` were run.
FilteredEpisodes collect(Env& env, const Policy& policy, const RolloutSettings& settings,
                         PolicyInput input, int wanted, int attempts, double min_return) {
  const EnvSpec& spec = env.spec();
  const bool sees_state = input == PolicyInput::kState;
  // The actor's view: the env as the policy sees it (the state's width for kState).
  EnvSpec seen = spec;
  if (sees_state) seen.obs_dim = spec.state_dim;
  require_policy_fits(policy, seen, sees_state ? "collect (policy on the state)" : "collect");
  std::vector<float> state_input(sees_state ? spec.state_dim : 0);
  const bool box = spec.action_space.is_box();
  const int act_dim = spec.action_space.dim();
  Dataset data;
  data.env_id = spec.id;
  data.set_action_space(spec.action_space);
  data.observations.resize(0, spec.obs_dim);
  data.next_observations.resize(0, spec.obs_dim);
  if (box) data.continuous_actions.resize(0, act_dim);
  RolloutActor actor(seen, settings.stochastic, settings.action_seed.value_or(settings.seed));
  // Reserve by the time limit so one episode does not reallocate per step.
  const int cap = spec.max_episode_steps > 0 ? spec.max_episode_steps : 1000;
  Episode ep;
  FilteredEpisodes out;
  for (int k = 0; k < attempts && data.num_episodes() < wanted; ++k) {
    const uint64_t reset_seed = settings.seed + static_cast<uint64_t>(k);
    env.reset(reset_seed);
    ep.observations.resize(cap, spec.obs_dim);
    ep.next_observations.resize(cap, spec.obs_dim);
    if (box) ep.continuous_actions.resize(cap, act_dim);
    ep.actions.clear();
    ep.rewards.clear();
    int t = 0;
    while (true) {
      if (t == ep.observations.rows()) {
        ep.observations.conservativeResize(2 * t, Eigen::NoChange);
        ep.next_observations.conservativeResize(2 * t, Eigen::NoChange);
        if (box) ep.continuous_actions.conservativeResize(2 * t, Eigen::NoChange);
      }
      auto o = env.observation();
      for (int i = 0; i < spec.obs_dim; ++i) ep.observations(t, i) = o[i];
      if (sees_state) {
        const auto st = env.state();
        for (int i = 0; i < spec.state_dim; ++i) state_input[i] = static_cast<float>(st[i]);
      }
      const ActionView action =
          sees_state ? actor.choose(policy, state_input) : actor.choose(policy, o);
      // The action as executed (a Box action after clipping to the env's bounds).
      if (box) {
        for (int j = 0; j < act_dim; ++j) ep.continuous_actions(t, j) = action.values()[j];
      } else {
        ep.actions.push_back(action.index());
      }
      StepResult r = env.step(action);
      auto o2 = env.observation();
      for (int i = 0; i < spec.obs_dim; ++i) ep.next_observations(t, i) = o2[i];
      ep.rewards.push_back(r.reward);
      ++t;
      if (r.terminated || r.truncated) {
        ep.terminated = r.terminated;
        ep.truncated = r.truncated;
        break;
      }
    }
    ep.observations.conservativeResize(t, Eigen::NoChange);
    ep.next_observations.conservativeResize(t, Eigen::NoChange);
    if (box) ep.continuous_actions.conservativeResize(t, Eigen::NoChange);
    ++out.attempts;
    double ret = 0.0;
    for (double r : ep.rewards) ret += r;
    if (ret >= min_return) {
      data.append_episode(ep);
      out.reset_seeds.push_back(reset_seed);
    }
  }
  out.data = std::move(data);
  return out;
}

}  // namespace

Dataset collect_episodes(Env& env, const Policy& policy, const RolloutSettings& settings,
                         PolicyInput input) {
  require(settings.episodes > 0, "collect: episodes must be positive, got {}", settings.episodes);
  return collect(env, policy, settings, input, settings.episodes, settings.episodes,
                 -std::numeric_limits<double>::infinity())
      .data;
}

FilteredEpisodes collect_episodes_with_return(Env& env, const Policy& policy,
                                              const RolloutSettings& settings, double min_return,
                                              int max_attempts, PolicyInput input) {
  require(settings.episodes > 0, "collect: episodes must be positive, got {}", settings.episodes);
  require(!std::isnan(min_return), "collect: min_return is NaN");
  require(max_attempts >= settings.episodes, "collect: max_attempts {} is below the {} episodes",
          max_attempts, settings.episodes);
  return collect(env, policy, settings, input, settings.episodes, max_attempts, min_return);
}

}  // namespace batchirl
