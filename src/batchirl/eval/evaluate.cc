#include "batchirl/eval/evaluate.h"

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/rl/random_box_policy.h"

namespace batchirl {
namespace {
using nlohmann::json;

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

bool is_uniform_random(const Policy& policy) { return is_random_policy(policy); }

RolloutSettings eval_rollout_settings(const Policy& policy, const EvalSettings& settings) {
  RolloutSettings r;
  r.episodes = settings.episodes;
  r.seed = settings.seed;
  r.stochastic = is_uniform_random(policy);
  r.gamma = settings.gamma;
  return r;
}

EvalResult evaluate(Env& env, const Policy& policy, const Policy* expert, const Dataset* heldout,
                    const EvalSettings& settings) {
  const EnvSpec& spec = env.spec();
  require(settings.episodes > 0, "evaluate: episodes must be positive, got {}", settings.episodes);
  for (int k : settings.top_k) require(k >= 1, "evaluate: top-k: k must be at least 1, got {}", k);
  require(settings.heldout_set == "test" || settings.heldout_set == "validation",
          "evaluate: heldout_set must be test or validation, got '{}'", settings.heldout_set);
  if (settings.gamma) {
    require(*settings.gamma >= 0.0 && *settings.gamma <= 1.0,
            "evaluate: gamma must be in [0, 1], got {}", *settings.gamma);
  }
  require_fits(policy, "policy", spec);
  if (expert) {
    EnvSpec expert_spec = spec;
    if (settings.expert_acts_on_state) expert_spec.obs_dim = spec.state_dim;
    require_fits(*expert, "expert", expert_spec);
  }
  // Before any rollout, so a wrong file fails at once rather than after minutes of simulation.
  if (heldout) {
    require(heldout->obs_dim() == spec.obs_dim && heldout->num_actions == spec.num_actions,
            "evaluate: the held-out episodes ({} obs, {} actions) do not fit {} ({} obs, {} "
            "actions)",
            heldout->obs_dim(), heldout->num_actions, spec.id, spec.obs_dim, spec.num_actions);
  }

  EvalResult result;
  result.policy = rollout_returns(env, policy, eval_rollout_settings(policy, settings));
  // Uniform over the actions (a Box: U(low, high) per value, as action_space.sample()).
  const std::shared_ptr<Policy> random = make_random_policy(spec.obs_dim, spec.action_space);
  result.random = rollout_returns(env, *random, eval_rollout_settings(*random, settings));
  if (expert) {
    RolloutSettings rs = eval_rollout_settings(*expert, settings);
    rs.act_on_state = settings.expert_acts_on_state;
    result.expert = rollout_returns(env, *expert, rs);
    if (result.expert->mean > result.random.mean) {
      result.normalized_return =
          normalized_return(result.policy.mean, result.random.mean, result.expert->mean);
    }
  }
  if (settings.gamma) {
    auto discounted = [](const ReturnStats& s) {
      return summarize_returns(s.discounted, s.lengths);
    };
    DiscountedReturns d;
    d.gamma = *settings.gamma;
    d.policy = discounted(result.policy);
    d.random = discounted(result.random);
    if (result.expert) {
      d.expert = discounted(*result.expert);
      result.value_error = std::abs(d.expert->mean - d.policy.mean);
    }
    result.discounted = std::move(d);
  }
  result.heldout_set = settings.heldout_set;
  for (int k : settings.top_k) {
    TopKMatch t{k, std::nullopt};
    // Box actions have no ranking to match: null, as a k ≥ |A| is.
    if (heldout && heldout->action_kind == ActionKind::kDiscrete)
      t.match = top_k_match(policy, *heldout, k);
    result.top_k.push_back(t);
  }
  if (heldout && heldout->action_kind == ActionKind::kContinuous)
    result.action_mse = greedy_action_mse(policy, *heldout);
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
  for (const TopKMatch& t : result.top_k) {
    j[result.heldout_set + "_top" + std::to_string(t.k)] = value(t.match);
  }
  if (result.action_mse) j[result.heldout_set + "_action_mse"] = *result.action_mse;
  const std::optional<DiscountedReturns>& d = result.discounted;
  j["gamma"] = d ? json(d->gamma) : json(nullptr);
  j["discounted_return"] = d ? json(d->policy.mean) : json(nullptr);
  j["expert_discounted_return"] = d && d->expert ? json(d->expert->mean) : json(nullptr);
  j["random_discounted_return"] = d ? json(d->random.mean) : json(nullptr);
  j["value_error"] = value(result.value_error);
  return j;
}

}  // namespace batchirl
