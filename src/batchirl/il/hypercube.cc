#include "batchirl/il/hypercube.h"

#include <memory>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/env/hypercube_nav.h"

namespace batchirl::il {

bool is_hypercube_env(const std::string& env_id) { return env_id.starts_with("HypercubeNav-"); }

namespace {

std::unique_ptr<Env> make_hypercube(const std::string& env_id) {
  require(is_hypercube_env(env_id), "'{}' is not a HypercubeNav environment", env_id);
  return make_env(env_id);
}

// One episode; act gives the action for the env as it stands. Returns the steps to the goal (the
// time limit if never reached).
template <typename Act>
int run_episode(Env& env, uint64_t seed, Act&& act, Episode* record) {
  env.reset(seed);
  const int obs_dim = env.spec().obs_dim;
  std::vector<float> obs, next;
  for (int t = 1;; ++t) {
    obs.assign(env.observation().begin(), env.observation().end());
    const int a = act(env);
    const StepResult r = env.step(a);
    if (record) {
      next.assign(env.observation().begin(), env.observation().end());
      const auto row = static_cast<Eigen::Index>(t - 1);
      record->observations.conservativeResize(row + 1, obs_dim);
      record->next_observations.conservativeResize(row + 1, obs_dim);
      for (int i = 0; i < obs_dim; ++i) {
        record->observations(row, i) = obs[i];
        record->next_observations(row, i) = next[i];
      }
      record->actions.push_back(a);
      record->rewards.push_back(r.reward);
      record->terminated = r.terminated;
      record->truncated = r.truncated;
    }
    if (r.terminated) return t;
    if (r.truncated) return env.spec().max_episode_steps;
  }
}

// hypercube_expert_action read off a state row: a group's count from its first coordinate.
class ExpertOnState : public Policy {
 public:
  ExpertOnState(const HypercubeNavConfig& c, int state_dim) : c_(c), state_dim_(state_dim) {}
  int num_actions() const override { return HypercubeNav::kNumActions; }
  int obs_dim() const override { return state_dim_; }
  std::string name() const override { return "hypercube-expert"; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    require(obs.cols() == state_dim_, "hypercube expert: {} columns, the state has {}", obs.cols(),
            state_dim_);
    probs.setZero(obs.rows(), HypercubeNav::kNumActions);
    HypercubeNav env(HypercubeNav::make_spec("expert", c_), c_);
    std::vector<double> s(state_dim_);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      for (int j = 0; j < state_dim_; ++j) s[j] = obs(i, j);
      env.set_state(s);
      probs(i, hypercube_expert_action(env)) = 1.0f;
    }
  }

 private:
  HypercubeNavConfig c_;
  int state_dim_;
};

}  // namespace

std::shared_ptr<Policy> hypercube_expert_policy(const std::string& env_id) {
  auto env = make_hypercube(env_id);
  return std::make_shared<ExpertOnState>(dynamic_cast<const HypercubeNav&>(*env).config(),
                                         env->spec().state_dim);
}

Dataset hypercube_expert_demos(const std::string& env_id, int episodes, uint64_t seed) {
  require(episodes >= 1, "hypercube demos: episodes must be >= 1, got {}", episodes);
  auto env = make_hypercube(env_id);
  const auto& nav = dynamic_cast<const HypercubeNav&>(*env);
  Dataset d;
  d.env_id = env_id;
  d.num_actions = HypercubeNav::kNumActions;
  for (int e = 0; e < episodes; ++e) {
    Episode ep;
    run_episode(
        *env, seed + e, [&](const Env&) { return hypercube_expert_action(nav); }, &ep);
    d.append_episode(ep);
  }
  return d;
}

TimeToGoal summarize_time_to_goal(std::vector<int> steps, int limit) {
  require(!steps.empty(), "time to goal: no episodes");
  TimeToGoal t;
  t.steps = std::move(steps);
  int reached = 0;
  for (int s : t.steps) reached += s < limit ? 1 : 0;
  t.mean_steps =
      std::accumulate(t.steps.begin(), t.steps.end(), 0.0) / static_cast<double>(t.steps.size());
  t.reached_fraction = static_cast<double>(reached) / static_cast<double>(t.steps.size());
  return t;
}

TimeToGoal hypercube_expert_time_to_goal(const std::string& env_id, int episodes, uint64_t seed) {
  require(episodes >= 1, "time to goal: episodes must be >= 1, got {}", episodes);
  auto env = make_hypercube(env_id);
  const auto& nav = dynamic_cast<const HypercubeNav&>(*env);
  std::vector<int> steps;
  for (int e = 0; e < episodes; ++e)
    steps.push_back(run_episode(
        *env, seed + e, [&](const Env&) { return hypercube_expert_action(nav); }, nullptr));
  return summarize_time_to_goal(std::move(steps), env->spec().max_episode_steps);
}

TimeToGoal policy_time_to_goal(const std::string& env_id, const Policy& policy, int episodes,
                               uint64_t seed, bool stochastic) {
  require(episodes >= 1, "time to goal: episodes must be >= 1, got {}", episodes);
  auto env = make_hypercube(env_id);
  require(
      policy.obs_dim() == env->spec().obs_dim && policy.num_actions() == HypercubeNav::kNumActions,
      "time to goal: the policy ({} obs, {} actions) does not fit {}", policy.obs_dim(),
      policy.num_actions(), env_id);
  // The policy's draws come from a stream apart from the env's reset seeds.
  Pcg64 rng(SeedSequence(seed ^ 0x74746f67ULL));
  RowMatrixF obs(1, env->spec().obs_dim);
  ActionBatch a;
  std::vector<int> steps;
  auto act = [&](const Env& e) {
    for (int i = 0; i < obs.cols(); ++i) obs(0, i) = e.observation()[i];
    policy.act(obs, stochastic ? &rng : nullptr, a);
    return a.indices[0];
  };
  for (int e = 0; e < episodes; ++e) steps.push_back(run_episode(*env, seed + e, act, nullptr));
  return summarize_time_to_goal(std::move(steps), env->spec().max_episode_steps);
}

}  // namespace batchirl::il
