#include "batchirl/eval/collect.h"

#include "batchirl/core/error.h"

namespace batchirl {

Dataset collect_episodes(Env& env, const Policy& policy, const RolloutSettings& settings) {
  require(settings.episodes > 0, "collect: episodes must be positive, got {}", settings.episodes);
  const EnvSpec& spec = env.spec();
  require(policy.obs_dim() == spec.obs_dim && policy.num_actions() == spec.num_actions,
          "collect: policy ({} obs, {} actions) does not fit {} ({} obs, {} actions)",
          policy.obs_dim(), policy.num_actions(), spec.id, spec.obs_dim, spec.num_actions);
  Dataset data;
  data.env_id = spec.id;
  data.action_kind = ActionKind::kDiscrete;
  data.num_actions = spec.num_actions;
  data.observations.resize(0, spec.obs_dim);
  data.next_observations.resize(0, spec.obs_dim);
  Pcg64 action_rng(settings.seed);
  RowMatrixF obs(1, spec.obs_dim), probs;
  // Reserve by the time limit so one episode does not reallocate per step.
  const int cap = spec.max_episode_steps > 0 ? spec.max_episode_steps : 1000;
  Episode ep;
  for (int k = 0; k < settings.episodes; ++k) {
    env.reset(settings.seed + static_cast<uint64_t>(k));
    ep.observations.resize(cap, spec.obs_dim);
    ep.next_observations.resize(cap, spec.obs_dim);
    ep.actions.clear();
    ep.rewards.clear();
    int t = 0;
    while (true) {
      if (t == ep.observations.rows()) {
        ep.observations.conservativeResize(2 * t, Eigen::NoChange);
        ep.next_observations.conservativeResize(2 * t, Eigen::NoChange);
      }
      auto o = env.observation();
      for (int i = 0; i < spec.obs_dim; ++i) obs(0, i) = ep.observations(t, i) = o[i];
      policy.probabilities(obs, probs);
      std::span<const float> row(probs.data(), static_cast<std::size_t>(probs.cols()));
      int action = settings.stochastic ? sample_index(row, action_rng) : argmax(row);
      StepResult r = env.step(action);
      auto o2 = env.observation();
      for (int i = 0; i < spec.obs_dim; ++i) ep.next_observations(t, i) = o2[i];
      ep.actions.push_back(action);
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
    data.append_episode(ep);
  }
  return data;
}

}  // namespace batchirl
