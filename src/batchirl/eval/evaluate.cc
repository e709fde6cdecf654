#include "batchirl/eval/evaluate.h"

#include "batchirl/core/error.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {

void require_fits(const Policy& policy, const char* what, const EnvSpec& spec) {
  require(policy.obs_dim() == spec.obs_dim && policy.num_actions() == spec.num_actions,
          "evaluate: the {} '{}' ({} obs, {} actions) does not fit {} ({} obs, {} actions)", what,
          policy.name(), policy.obs_dim(), policy.num_actions(), spec.id, spec.obs_dim,
          spec.num_actions);
}

}  // namespace

std::optional<double> EvalResult::top(int k) const {
  for (const TopKMatch& t : top_k) {
    if (t.k == k) return t.match;
  }
  return std::nullopt;
}

bool is_uniform_random(const Policy& policy) {
  return dynamic_cast<const RandomPolicy*>(&policy) != nullptr;
}

RolloutSettings eval_rollout_settings(const Policy& policy, const EvalSettings& settings) {
  RolloutSettings r;
  r.episodes = settings.episodes;
  r.seed = settings.seed;
  r.stochastic = is_uniform_random(policy);
  return r;
}

EvalResult evaluate(Env& env, const Policy& policy, const Policy* expert, const Dataset* heldout,
                    const EvalSettings& settings) {
  const EnvSpec& spec = env.spec();
  require(settings.episodes > 0, "evaluate: episodes must be positive, got {}", settings.episodes);
  for (int k : settings.top_k) require(k >= 1, "evaluate: top-k: k must be at least 1, got {}", k);
  require_fits(policy, "policy", spec);
  if (expert) require_fits(*expert, "expert", spec);
  // Before any rollout, so a wrong file fails at once rather than after minutes of simulation.
  if (heldout) {
    require(heldout->obs_dim() == spec.obs_dim && heldout->num_actions == spec.num_actions,
            "evaluate: the held-out episodes ({} obs, {} actions) do not fit {} ({} obs, {} "
            "actions)",
            heldout->obs_dim(), heldout->num_actions, spec.id, spec.obs_dim, spec.num_actions);
  }

  EvalResult result;
  result.policy = rollout_returns(env, policy, eval_rollout_settings(policy, settings));
  const RandomPolicy random(spec.obs_dim, spec.num_actions);
  result.random = rollout_returns(env, random, eval_rollout_settings(random, settings));
  if (expert) {
    result.expert = rollout_returns(env, *expert, eval_rollout_settings(*expert, settings));
    if (result.expert->mean > result.random.mean) {
      result.normalized_return =
          normalized_return(result.policy.mean, result.random.mean, result.expert->mean);
    }
  }
  for (int k : settings.top_k) {
    TopKMatch t{k, std::nullopt};
    if (heldout) t.match = top_k_match(policy, *heldout, k);
    result.top_k.push_back(t);
  }
  return result;
}

nlohmann::json to_json(const EvalResult& result) {
  auto value = [](const std::optional<double>& x) {
    return x ? nlohmann::json(*x) : nlohmann::json(nullptr);
  };
  nlohmann::json j = {{"mean_return", result.policy.mean},
                      {"std_return", result.policy.std},
                      {"expert_return", result.expert ? nlohmann::json(result.expert->mean)
                                                      : nlohmann::json(nullptr)},
                      {"random_return", result.random.mean},
                      {"normalized_return", value(result.normalized_return)}};
  for (const TopKMatch& t : result.top_k) j["top" + std::to_string(t.k)] = value(t.match);
  return j;
}

}  // namespace batchirl
