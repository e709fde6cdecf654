// Reading a MIMIC-III-sized sepsis cohort: ~18k patients × ≤ 20 windows ≈ 250k rows of the 54
// mimic_sepsis columns. The file is generated once (random values written as pandas writes them:
// shortest round-trip floats, about 19 characters for a z-score), then read_mimic_sepsis runs on
// it; items/s is rows per second, bytes/s the file's throughput.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/rng.h"
#include "batchirl/data/mimic_sepsis_io.h"

namespace {

namespace fs = std::filesystem;

constexpr int64_t kRows = 250'000;

struct CohortFile {
  fs::path path;
  int64_t rows = 0;
  int64_t bytes = 0;
  CohortFile() {
    path = fs::temp_directory_path() / fmt::format("batchirl_mimic_bench_{}.csv", ::getpid());
    batchirl::Pcg64 rng(3);
    fmt::memory_buffer out;
    auto put = [&]<typename... A>(fmt::format_string<A...> f, A&&... args) {
      fmt::format_to(std::back_inserter(out), f, std::forward<A>(args)...);
    };
    const std::vector<std::string> cols = batchirl::mimic_sepsis_columns();
    for (std::size_t c = 0; c < cols.size(); ++c) put("{}{}", c ? "," : "", cols[c]);
    put("\n");
    int64_t traj = 0;
    while (rows < kRows) {
      ++traj;
      const int64_t length = 1 + static_cast<int64_t>(rng.uniform() * 20);
      const bool died = rng.uniform() < 0.25;
      for (int64_t step = 0; step < length && rows < kRows; ++step, ++rows) {
        const bool last = step + 1 == length || rows + 1 == kRows;
        const int action = static_cast<int>(rng.uniform() * 25);
        put("{},{},{:.1f},{:.1f},{:.1f}", traj, step, 4.3e9, 4.3e9 + 14400.0 * step,
            200000.0 + traj);
        for (std::size_t j = 0; j < batchirl::kMimicSepsisFeatures.size(); ++j) {
          if (j == 0 || j == 1 || j == 3) {
            put(",{}", rng.uniform() < 0.5 ? -0.5 : 0.5);
          } else if (j == 2) {  // consistent with the action's vasopressor bin
            put(",{}", action % 5 == 0 ? -2.3025850929940455 : -2.0 + rng.uniform() * 2);
          } else {
            put(",{}", rng.normal());
          }
        }
        put(",{},{}\n", action, last ? (died ? "-1.0" : "1.0") : "0.0");
      }
    }
    bytes = static_cast<int64_t>(out.size());
    batchirl::write_text_atomically(path, fmt::to_string(out));
  }
  ~CohortFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};

const CohortFile& cohort_file() {
  static const CohortFile file;
  return file;
}

void BM_ReadMimicSepsis(benchmark::State& state) {
  const CohortFile& file = cohort_file();
  const batchirl::MimicSepsisSettings settings{.task = state.range(0) == 0
                                                           ? batchirl::MimicSepsisTask::kVaso5
                                                           : batchirl::MimicSepsisTask::kFull25};
  for (auto _ : state) {
    batchirl::MimicSepsisCohort c = batchirl::read_mimic_sepsis(file.path, settings);
    benchmark::DoNotOptimize(c.dataset.observations.data());
  }
  state.SetItemsProcessed(state.iterations() * file.rows);
  state.SetBytesProcessed(state.iterations() * file.bytes);
  state.SetLabel(state.range(0) == 0 ? "vaso5" : "full25");
}
BENCHMARK(BM_ReadMimicSepsis)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
