// Throughput of the Eigen network core at the thesis's sizes (Table 4.5.3: 2×128 tanh, batch 64,
// Adam) — one train step (forward + MSE + backward + Adam) and single-sample inference — and, when
// built with BATCHIRL_BENCH_TORCH (LibTorch found by CMake), the same network in LibTorch in the
// same binary. Both run single-threaded in float32.
#include <benchmark/benchmark.h>

#include <cmath>

#include "batchirl/core/rng.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/losses.h"
#include "batchirl/nn/network.h"

#ifdef BATCHIRL_BENCH_TORCH
#include <torch/torch.h>
#endif

namespace {

using batchirl::nn::RowMatrix;

constexpr int kInput = 4, kHidden = 128, kOutput = 3, kBatch = 64;

RowMatrix<float> random_rows(int rows, int cols, uint64_t seed) {
  batchirl::Pcg64 rng(seed);
  RowMatrix<float> m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = static_cast<float>(rng.normal());
  return m;
}

batchirl::nn::Architecture mlp() {
  batchirl::nn::Architecture arch;
  arch.input_dim = kInput;
  arch.parts.push_back(batchirl::nn::mlp_part("q", {kHidden, kHidden}, kOutput));
  return arch;
}

// Train steps (forward, MSE, backward, Adam) of a network on fixed x, y while the state runs.
void train_steps(benchmark::State& state, const batchirl::nn::Architecture& arch,
                 const RowMatrix<float>& x, const RowMatrix<float>& y) {
  batchirl::nn::Network<float> net(arch, 1);
  batchirl::nn::Adam<float> adam(batchirl::nn::AdamSettings{}, net.num_params());
  RowMatrix<float> d;
  for (auto _ : state) {
    benchmark::DoNotOptimize(batchirl::nn::mse<float>(net.forward(0, x), y, d));
    net.zero_grad();
    net.backward(0, d);
    adam.step(net.params(), net.grads());
  }
}

void BM_EigenTrainStep(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  train_steps(state, mlp(), random_rows(batch, kInput, 2), random_rows(batch, kOutput, 3));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EigenTrainStep)->Arg(32)->Arg(kBatch);

void BM_EigenInferOne(benchmark::State& state) {
  batchirl::nn::Network<float> net(mlp(), 1);
  const RowMatrix<float> x = random_rows(1, kInput, 2);
  for (auto _ : state) benchmark::DoNotOptimize(net.forward(0, x).data());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EigenInferOne);

void BM_EigenPredictOneConst(benchmark::State& state) {  // allocating, thread-safe path
  const batchirl::nn::Network<float> net(mlp(), 1);
  const RowMatrix<float> x = random_rows(1, kInput, 2);
  for (auto _ : state) benchmark::DoNotOptimize(net.predict(0, x).data());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EigenPredictOneConst);

void BM_EigenInferBatch(benchmark::State& state) {
  batchirl::nn::Network<float> net(mlp(), 1);
  const RowMatrix<float> x = random_rows(kBatch, kInput, 2);
  for (auto _ : state) benchmark::DoNotOptimize(net.forward(0, x).data());
  state.SetItemsProcessed(state.iterations() * kBatch);
}
BENCHMARK(BM_EigenInferBatch);

// The Q-network learners' shape (IQ-Learn, RCAL, AVRIL, EDM, ValueDICE's ν: 2×64 ELU) at the
// row count of a ValueDICE ν pass on LunarLander (256 pairs + 4 actions × (256 + starts) rows,
// 12 inputs), one train step, ELU against tanh on the same shape: tanh is Eigen's vectorised
// activation, so the ratio is what ELU's own cost adds.
batchirl::nn::Architecture q_mlp(batchirl::nn::Activation act) {
  batchirl::nn::Architecture arch;
  arch.input_dim = 12;
  arch.parts.push_back(batchirl::nn::mlp_part("nu", {64, 64}, 1, act, 1.0));
  return arch;
}

void BM_EigenTrainStepQShape(benchmark::State& state) {
  const auto act = static_cast<batchirl::nn::Activation>(state.range(0));
  const int rows = 1300;
  train_steps(state, q_mlp(act), random_rows(rows, 12, 2), random_rows(rows, 1, 3));
  state.SetItemsProcessed(state.iterations() * rows);
  state.SetLabel(act == batchirl::nn::Activation::kElu ? "elu" : "tanh");
}
BENCHMARK(BM_EigenTrainStepQShape)
    ->Arg(static_cast<int>(batchirl::nn::Activation::kElu))
    ->Arg(static_cast<int>(batchirl::nn::Activation::kTanh));

// The ELU expression the network used until session 18 (an Eigen select, whose evaluator is not
// vectorised and evaluates exp for every element, into a temporary), against the loop it uses now
// (exp only where z ≤ 0, in place), on one 1300×64 pre-activation. Same bits (nn tests).
void BM_EluSelectExpression(benchmark::State& state) {
  const RowMatrix<float> z0 = random_rows(1300, 64, 4);
  RowMatrix<float> z = z0;
  for (auto _ : state) {
    z = (z0.array() > 0.0f).select(z0.array(), z0.array().min(0.0f).exp() - 1.0f).matrix();
    benchmark::DoNotOptimize(z.data());
  }
  state.SetItemsProcessed(state.iterations() * z0.size());
}
BENCHMARK(BM_EluSelectExpression);

void BM_EluInPlaceLoop(benchmark::State& state) {
  const RowMatrix<float> z0 = random_rows(1300, 64, 4);
  RowMatrix<float> z = z0;
  for (auto _ : state) {
    z = z0;  // a copy, so that the loop sees the same inputs each time (the select reads z0)
    float* p = z.data();
    for (Eigen::Index i = 0, n = z.size(); i < n; ++i)
      if (!(p[i] > 0.0f)) p[i] = std::exp(p[i]) - 1.0f;
    benchmark::DoNotOptimize(z.data());
  }
  state.SetItemsProcessed(state.iterations() * z0.size());
}
BENCHMARK(BM_EluInPlaceLoop);

#ifdef BATCHIRL_BENCH_TORCH
torch::nn::Sequential torch_mlp() {
  torch::manual_seed(1);
  return torch::nn::Sequential(torch::nn::Linear(kInput, kHidden), torch::nn::Tanh(),
                               torch::nn::Linear(kHidden, kHidden), torch::nn::Tanh(),
                               torch::nn::Linear(kHidden, kOutput));
}

void BM_TorchTrainStep(benchmark::State& state) {
  torch::set_num_threads(1);
  const int batch = static_cast<int>(state.range(0));
  auto net = torch_mlp();
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(3e-4).eps(1e-4));
  const torch::Tensor x = torch::randn({batch, kInput}), y = torch::randn({batch, kOutput});
  for (auto _ : state) {
    adam.zero_grad();
    torch::Tensor loss = torch::mse_loss(net->forward(x), y);
    loss.backward();
    adam.step();
    benchmark::DoNotOptimize(loss.data_ptr());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TorchTrainStep)->Arg(32)->Arg(kBatch);

void BM_TorchInferOne(benchmark::State& state) {
  torch::set_num_threads(1);
  auto net = torch_mlp();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({1, kInput});
  for (auto _ : state) {
    torch::Tensor out = net->forward(x);
    benchmark::DoNotOptimize(out.data_ptr());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TorchInferOne);

void BM_TorchInferBatch(benchmark::State& state) {
  torch::set_num_threads(1);
  auto net = torch_mlp();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({kBatch, kInput});
  for (auto _ : state) {
    torch::Tensor out = net->forward(x);
    benchmark::DoNotOptimize(out.data_ptr());
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
}
BENCHMARK(BM_TorchInferBatch);
#endif

}  // namespace
