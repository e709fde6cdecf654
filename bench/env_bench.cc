// Step throughput of each environment: random actions from a pre-generated array, reset on
// terminated or truncated, as a rollout collector would run them. items_per_second = steps/s.
// Peer in the same run: one greedy decision of the thesis's 2×128 tanh Q-policy on one observation
// (what evaluation does each step), so "env step / policy decision" is a ratio from one run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/q_policy.h"

namespace {

bool registered(const std::string& id) {
  const std::vector<std::string> ids = batchirl::env_ids();
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

void BM_EnvStep(benchmark::State& state, const std::string& id) {
  if (!registered(id)) {  // LunarLander-v3 needs Box2D (BATCHIRL_WITH_BOX2D)
    state.SkipWithError((id + " is not built").c_str());
    return;
  }
  auto env = batchirl::make_env(id);
  const int n_actions = env->spec().num_actions;
  batchirl::Pcg64 rng(123);
  std::vector<int> actions(1 << 16);
  for (int& a : actions) a = static_cast<int>(rng.below(static_cast<uint64_t>(n_actions)));
  env->reset(0);
  std::size_t i = 0;
  for (auto _ : state) {
    const batchirl::StepResult r = env->step(actions[i]);
    i = (i + 1) & (actions.size() - 1);
    if (r.terminated || r.truncated) env->reset();
    benchmark::DoNotOptimize(env->observation().data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

void BM_PolicyDecision(benchmark::State& state, const std::string& id) {
  if (!registered(id)) {
    state.SkipWithError((id + " is not built").c_str());
    return;
  }
  auto env = batchirl::make_env(id);
  const batchirl::EnvSpec& spec = env->spec();
  batchirl::rl::QPolicy policy(
      batchirl::nn::Network<float>(
          batchirl::rl::q_architecture(spec.obs_dim, spec.num_actions, {128, 128}), 1),
      std::nullopt);
  env->reset(0);
  batchirl::RowMatrixF obs(1, spec.obs_dim), probs;
  for (int d = 0; d < spec.obs_dim; ++d) obs(0, d) = env->observation()[d];
  for (auto _ : state) {
    policy.probabilities(obs, probs);
    benchmark::DoNotOptimize(probs.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

BENCHMARK_CAPTURE(BM_PolicyDecision, CartPole_v1, std::string("CartPole-v1"));
BENCHMARK_CAPTURE(BM_PolicyDecision, Acrobot_v1, std::string("Acrobot-v1"));
BENCHMARK_CAPTURE(BM_EnvStep, CartPole_v1, std::string("CartPole-v1"));
BENCHMARK_CAPTURE(BM_EnvStep, MountainCar_v0, std::string("MountainCar-v0"));
BENCHMARK_CAPTURE(BM_EnvStep, Acrobot_v1, std::string("Acrobot-v1"));
BENCHMARK_CAPTURE(BM_PolicyDecision, LunarLander_v3, std::string("LunarLander-v3"));
// Box2D: a new world at every reset, 6 bodies' worth of solver work per step.
BENCHMARK_CAPTURE(BM_EnvStep, LunarLander_v3, std::string("LunarLander-v3"));

}  // namespace
