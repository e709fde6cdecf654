#include "batchirl/rl/rollout.h"

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

// Picks the policy that acts this episode: the policy itself, or one mixture component.
const Policy& episode_policy(const Policy& policy, bool per_episode, Pcg64& mix_rng) {
  const auto* mixture = dynamic_cast<const MixturePolicy*>(&policy);
  if (!mixture || !per_episode) return policy;
  std::vector<float> weights(mixture->weights().begin(), mixture->weights().end());
  return *mixture->components()[sample_index(weights, mix_rng)];
}

}  // namespace

void require_policy_fits(const Policy& policy, const EnvSpec& env, const std::string& who) {
  const ActionSpace space = policy.action_space();
  if (space.is_discrete() && env.action_space.is_discrete()) {
    require(policy.obs_dim() == env.obs_dim && policy.num_actions() == env.num_actions,
            "{}: policy ({} obs, {} actions) does not fit {} ({} obs, {} actions)", who,
            policy.obs_dim(), policy.num_actions(), env.id, env.obs_dim, env.num_actions);
    return;
  }
  require(policy.obs_dim() == env.obs_dim && space.same_kind_and_size(env.action_space),
          "{}: policy ({} obs, {}) does not fit {} ({} obs, {})", who, policy.obs_dim(),
          space.describe(), env.id, env.obs_dim, env.action_space.describe());
}

RolloutActor::RolloutActor(const EnvSpec& env, bool stochastic, uint64_t seed)
    : space_(env.action_space), stochastic_(stochastic), rng_(seed), obs_(1, env.obs_dim) {}

ActionView RolloutActor::choose(const Policy& policy, std::span<const float> observation) {
  for (int i = 0; i < obs_.cols(); ++i) obs_(0, i) = observation[i];
  if (space_.is_discrete()) {
    policy.probabilities(obs_, probs_);
    std::span<const float> row(probs_.data(), static_cast<std::size_t>(probs_.cols()));
    return ActionView::discrete(stochastic_ ? sample_index(row, rng_) : argmax(row));
  }
  policy.act(obs_, stochastic_ ? &rng_ : nullptr, batch_);
  std::span<float> values(batch_.values.data(), static_cast<std::size_t>(batch_.values.cols()));
  space_.clip(values);
  return ActionView::box(values);
}

ReturnStats rollout_returns(Env& env, const Policy& policy, const RolloutSettings& settings) {
  require(settings.episodes > 0, "rollout: episodes must be positive, got {}", settings.episodes);
  if (settings.act_on_state) {
    EnvSpec state_spec = env.spec();
    state_spec.obs_dim = state_spec.state_dim;
    require_policy_fits(policy, state_spec, "rollout (acting on the state)");
  } else {
    require_policy_fits(policy, env.spec(), "rollout");
  }
  std::vector<float> state_obs(settings.act_on_state ? env.spec().state_dim : 0);
  auto seen = [&]() -> std::span<const float> {
    if (!settings.act_on_state) return env.observation();
    const std::span<const double> st = env.state();
    for (std::size_t i = 0; i < state_obs.size(); ++i) state_obs[i] = static_cast<float>(st[i]);
    return state_obs;
  };
  RolloutActor action_chooser(env.spec(), settings.stochastic,
                              settings.action_seed.value_or(settings.seed));
  Pcg64 mix_rng(settings.seed + 1000000000ULL);
  if (settings.gamma) {
    require(*settings.gamma >= 0.0 && *settings.gamma <= 1.0,
            "rollout: gamma must be in [0, 1], got {}", *settings.gamma);
  }
  std::vector<double> returns, discounted;
  std::vector<int> lengths;
  for (int k = 0; k < settings.episodes; ++k) {
    const Policy& actor = episode_policy(policy, settings.mixture_per_episode, mix_rng);
    env.reset(settings.seed + static_cast<uint64_t>(k));
    double total = 0.0, total_discounted = 0.0, weight = 1.0;
    int steps = 0;
    while (true) {
      StepResult r = env.step(action_chooser.choose(actor, seen()));
      total += r.reward;
      if (settings.gamma) {
        total_discounted += weight * r.reward;
        weight *= *settings.gamma;
      }
      ++steps;
      if (r.terminated || r.truncated) break;
    }
    returns.push_back(total);
    lengths.push_back(steps);
    if (settings.gamma) discounted.push_back(total_discounted);
  }
  ReturnStats stats = summarize_returns(std::move(returns), std::move(lengths));
  stats.discounted = std::move(discounted);
  return stats;
}

ReturnStats summarize_returns(std::vector<double> returns, std::vector<int> lengths) {
  ReturnStats s;
  s.returns = std::move(returns);
  s.lengths = std::move(lengths);
  if (s.returns.empty()) return s;
  double sum = 0.0;
  for (double r : s.returns) sum += r;
  s.mean = sum / static_cast<double>(s.returns.size());
  double sq = 0.0;
  for (double r : s.returns) sq += (r - s.mean) * (r - s.mean);
  s.std = std::sqrt(sq / static_cast<double>(s.returns.size()));
  return s;
}

double normalized_return(double value, double random_value, double expert_value) {
  require(expert_value > random_value,
          "normalized return: expert return {} is not above random return {}", expert_value,
          random_value);
  return (value - random_value) / (expert_value - random_value);
}

}  // namespace batchirl
