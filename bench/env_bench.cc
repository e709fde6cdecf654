// Step throughput of each environment: random actions from a pre-generated array, reset on
// terminated or truncated, as a rollout collector would run them. items_per_second = steps/s.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/env/env.h"

namespace {

void BM_EnvStep(benchmark::State& state, const std::string& id) {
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

BENCHMARK_CAPTURE(BM_EnvStep, CartPole_v1, std::string("CartPole-v1"));
BENCHMARK_CAPTURE(BM_EnvStep, MountainCar_v0, std::string("MountainCar-v0"));
BENCHMARK_CAPTURE(BM_EnvStep, Acrobot_v1, std::string("Acrobot-v1"));

}  // namespace
