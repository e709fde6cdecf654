// Replay throughput for Double DQN: one step = sample a batch of 64 and update its 64 priorities.
// Prioritised (sum tree) and uniform buffers run side by side for N = 1e4, 1e5, 1e6; after the
// runs, the PER / uniform time ratio per N is printed.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/rl/replay.h"

namespace {

constexpr std::size_t kBatch = 64;

// Pre-drawn TD errors so the timed loop measures the buffer, not the error generator.
std::vector<double> td_errors(std::size_t n) {
  batchirl::Pcg64 rng(1);
  std::vector<double> td(n);
  for (double& d : td) d = rng.normal();
  return td;
}

template <typename Buffer>
void run_steps(benchmark::State& state, Buffer& buffer) {
  const std::vector<double> td = td_errors(kBatch * 1024);
  std::size_t offset = 0;
  int64_t step = 0;
  for (auto _ : state) {
    batchirl::rl::ReplaySample s = buffer.sample(kBatch, step++);
    buffer.update_priorities(s.slots, std::span<const double>(td.data() + offset, kBatch));
    offset = (offset + kBatch) % td.size();
    benchmark::DoNotOptimize(s.weights.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(kBatch));
}

void BM_Prioritized(benchmark::State& state) {
  batchirl::rl::PrioritizedReplay buffer(static_cast<std::size_t>(state.range(0)), 7);
  buffer.fill();
  // Spread the priorities first so the tree is not uniform.
  std::vector<std::size_t> all(buffer.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  buffer.update_priorities(all, td_errors(all.size()));
  run_steps(state, buffer);
}

void BM_Uniform(benchmark::State& state) {
  batchirl::rl::UniformReplay buffer(static_cast<std::size_t>(state.range(0)), 7);
  buffer.fill();
  run_steps(state, buffer);
}

BENCHMARK(BM_Prioritized)->Arg(10000)->Arg(100000)->Arg(1000000);
BENCHMARK(BM_Uniform)->Arg(10000)->Arg(100000)->Arg(1000000);

// Console output as usual, plus the time per step of each run for the ratio table.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) ns_[r.benchmark_name()] = r.GetAdjustedRealTime();
  }
  void print_ratios() const {
    for (const char* n : {"10000", "100000", "1000000"}) {
      auto p = ns_.find(std::string("BM_Prioritized/") + n);
      auto u = ns_.find(std::string("BM_Uniform/") + n);
      if (p == ns_.end() || u == ns_.end()) continue;
      std::printf("N=%-8s prioritized/uniform time ratio: %.2f\n", n, p->second / u->second);
    }
  }

 private:
  std::map<std::string, double> ns_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  benchmark::Shutdown();
  return 0;
}
