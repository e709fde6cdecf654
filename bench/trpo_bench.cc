// Throughput of TRPO (rl/trpo.h) with the authors' settings (2×100 tanh policy and value, CG 10,
// batches of 5000 steps): one whole iteration on CartPole-v1 — sampling, GAE, the natural step
// with its line search, the value fit — in env steps per second; and one Fisher-vector product on
// a batch of 5000 observations, the unit the 10 CG iterations repeat.
#include <benchmark/benchmark.h>

#include "batchirl/core/rng.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/trpo.h"
#include "batchirl/rl/trpo_policy.h"

namespace {

void BM_TrpoIterationCartPole(benchmark::State& state) {
  auto env = batchirl::make_env("CartPole-v1");
  batchirl::rl::TrpoSettings s;
  s.batch_steps = state.range(0);
  batchirl::rl::TrpoTrainer trainer(env->spec(), s);
  int64_t steps = 0;
  for (auto _ : state) steps += trainer.iterate(*env).steps;
  state.SetItemsProcessed(steps);
}
BENCHMARK(BM_TrpoIterationCartPole)->Arg(5000)->Unit(benchmark::kMillisecond);

void BM_TrpoFisherVectorProduct(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  batchirl::rl::TrpoPolicyModel model(batchirl::ActionSpace::discrete(2), 4, {100, 100}, 0.0, 1);
  batchirl::Pcg64 rng(2);
  batchirl::RowMatrixD x(n, 4);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.normal();
  Eigen::VectorXd v(model.num_params());
  for (auto& e : v) e = rng.normal();
  const batchirl::rl::FisherOperator fisher(model, x);
  for (auto _ : state) benchmark::DoNotOptimize(fisher(v).data());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * n);
}
BENCHMARK(BM_TrpoFisherVectorProduct)->Arg(5000)->Unit(benchmark::kMillisecond);

}  // namespace
