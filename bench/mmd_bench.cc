// The kernel sums behind GMMIL's reward: mean_j k(x_i, y_j) for every row of an N × D policy
// batch against M expert points, two Gaussian bandwidths (il/mmd_reward.h). Blocked GEMM form
// (‖x‖² + ‖y‖² − 2·X·Yᵀ per 256-row block) against the naive double loop over pairs in the same
// run, so "naive / blocked" is a ratio from one run. items_per_second = kernel pairs/s.
// Sizes: D = 21 (hypercube d = 5: 4 actions × 2·5 + 1 — discrete obs-only blocks), D = 201
// (d = 50), N = M = 4096; and the blocked form alone at N = M = 10⁴ (the scale the issue asks).
#include <benchmark/benchmark.h>

#include <cmath>
#include <utility>
#include <vector>

#include "batchirl/core/action_space.h"
#include "batchirl/core/rng.h"
#include "batchirl/il/mmd_reward.h"

namespace {

using batchirl::RowMatrixD;

RowMatrixD random_matrix(Eigen::Index n, Eigen::Index d, uint64_t seed) {
  batchirl::Pcg64 rng(seed);
  RowMatrixD x(n, d);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.normal() / static_cast<double>(d);
  return x;
}

const std::vector<double> kSigmas{0.5 * 441, 0.05 * 441};

// The obvious implementation: for each pair, the squared distance by a loop, then the kernel.
Eigen::VectorXd naive_row_means(const RowMatrixD& x, const RowMatrixD& y,
                                const std::vector<double>& sigmas) {
  Eigen::VectorXd out(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    double acc = 0;
    for (Eigen::Index j = 0; j < y.rows(); ++j) {
      double s = 0;
      for (Eigen::Index k = 0; k < x.cols(); ++k) {
        const double d = x(i, k) - y(j, k);
        s += d * d;
      }
      double kv = 0;
      for (double sg : sigmas) kv += std::exp(-sg * s);
      acc += kv / static_cast<double>(sigmas.size());
    }
    out[i] = acc / static_cast<double>(y.rows());
  }
  return out;
}

void BM_KernelRowMeansBlocked(benchmark::State& state) {
  const auto n = state.range(0), d = state.range(1);
  const RowMatrixD x = random_matrix(n, d, 1), y = random_matrix(n, d, 2);
  for (auto _ : state) {
    Eigen::VectorXd m = batchirl::il::kernel_row_means(x, y, kSigmas);
    benchmark::DoNotOptimize(m.data());
  }
  state.SetItemsProcessed(state.iterations() * n * n);
}

void BM_KernelRowMeansNaive(benchmark::State& state) {
  const auto n = state.range(0), d = state.range(1);
  const RowMatrixD x = random_matrix(n, d, 1), y = random_matrix(n, d, 2);
  for (auto _ : state) {
    Eigen::VectorXd m = naive_row_means(x, y, kSigmas);
    benchmark::DoNotOptimize(m.data());
  }
  state.SetItemsProcessed(state.iterations() * n * n);
}

// GMMIL's reward at d = 500 (D = 4 · 2 · 500 + 1 = 4001): the same rows as dense features and as
// GroupedFeatures (only same-action pairs need a product; il/mmd_reward.h). "dense / grouped" is
// the speed-up of the form MmdReward uses, for N = M rows with actions drawn uniformly.
std::pair<RowMatrixD, batchirl::il::GroupedFeatures> discrete_rows(Eigen::Index n, int obs_dim,
                                                                   uint64_t seed) {
  batchirl::Pcg64 rng(seed);
  batchirl::RowMatrixF obs(n, obs_dim);
  for (Eigen::Index i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.normal());
  batchirl::ActionBatch a;
  for (Eigen::Index i = 0; i < n; ++i) a.indices.push_back(static_cast<int32_t>(rng.below(4)));
  const batchirl::il::MmdFeatures feat(obs, a, batchirl::ActionSpace::discrete(4));
  return {feat(obs, a) / static_cast<double>(feat.dim()), feat.grouped(obs, a)};
}

void BM_KernelRowMeansDiscreteDense(benchmark::State& state) {
  const auto [x, gx] = discrete_rows(state.range(0), static_cast<int>(state.range(1)), 3);
  const std::vector<double> sigmas{0.5 * 4001 * 4001, 0.05 * 4001 * 4001};
  for (auto _ : state) {
    Eigen::VectorXd m = batchirl::il::kernel_row_means(x, x, sigmas);
    benchmark::DoNotOptimize(m.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(0));
}

void BM_KernelRowMeansDiscreteGrouped(benchmark::State& state) {
  const auto [x, gx] = discrete_rows(state.range(0), static_cast<int>(state.range(1)), 3);
  const std::vector<double> sigmas{0.5 * 4001 * 4001, 0.05 * 4001 * 4001};
  for (auto _ : state) {
    Eigen::VectorXd m = batchirl::il::kernel_row_means(gx, gx, sigmas);
    benchmark::DoNotOptimize(m.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(0));
}

BENCHMARK(BM_KernelRowMeansDiscreteDense)->Args({2048, 500})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KernelRowMeansDiscreteGrouped)->Args({2048, 500})->Unit(benchmark::kMillisecond);

BENCHMARK(BM_KernelRowMeansBlocked)
    ->Args({4096, 21})
    ->Args({4096, 201})
    ->Args({10000, 21})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KernelRowMeansNaive)
    ->Args({4096, 21})
    ->Args({4096, 201})
    ->Unit(benchmark::kMillisecond);

}  // namespace
