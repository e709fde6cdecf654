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

ReturnStats rollout_returns(Env& env, const Policy& policy, const RolloutSettings& settings) {
  require(settings.episodes > 0, "rollout: episodes must be positive, got {}", settings.episodes);
  require(policy.obs_dim() == env.spec().obs_dim && policy.num_actions() == env.spec().num_actions,
          "rollout: policy ({} obs, {} actions) does not fit {} ({} obs, {} actions)",
          policy.obs_dim(), policy.num_actions(), env.spec().id, env.spec().obs_dim,
          env.spec().num_actions);
  Pcg64 action_rng(settings.seed);
  Pcg64 mix_rng(settings.seed + 1000000000ULL);
  RowMatrixF obs(1, env.spec().obs_dim), probs;
  std::vector<double> returns;
  std::vector<int> lengths;
  for (int k = 0; k < settings.episodes; ++k) {
    const Policy& actor = episode_policy(policy, settings.mixture_per_episode, mix_rng);
    env.reset(settings.seed + static_cast<uint64_t>(k));
    double total = 0.0;
    int steps = 0;
    while (true) {
      auto o = env.observation();
      for (int i = 0; i < obs.cols(); ++i) obs(0, i) = o[i];
      actor.probabilities(obs, probs);
      std::span<const float> row(probs.data(), static_cast<std::size_t>(probs.cols()));
      int action = settings.stochastic ? sample_index(row, action_rng) : argmax(row);
      StepResult r = env.step(action);
      total += r.reward;
      ++steps;
      if (r.terminated || r.truncated) break;
    }
    returns.push_back(total);
    lengths.push_back(steps);
  }
  return summarize_returns(std::move(returns), std::move(lengths));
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
