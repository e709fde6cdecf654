#include "batchirl/eval/collect.h"

#include <vector>

#include "batchirl/core/error.h"

namespace batchirl {

Dataset collect_episodes(Env& env, const Policy& policy, const RolloutSettings& settings,
                         PolicyInput input) {
  require(settings.episodes > 0, "collect: episodes must be positive, got {}", settings.episodes);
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
  for (int k = 0; k < settings.episodes; ++k) {
    env.reset(settings.seed + static_cast<uint64_t>(k));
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
    data.append_episode(ep);
  }
  return data;
}

}  // namespace batchirl
