// Fuzz targets for every reader of user files (issue 13). Each takes arbitrary bytes, writes them
// where the reader expects its file, and reads it: batchirl::Error is the promised outcome for bad
// input; anything else (another exception, a sanitizer report, a crash, a hang) is a finding.
// Shared by the libFuzzer binaries (fuzz/fuzz_main.cc, one per target) and the corpus replay
// test in the ordinary suite (fuzz/corpus_test.cc), so every committed finding stays fixed.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/data/csv_io.h"
#include "batchirl/data/d4rl_io.h"
#include "batchirl/data/mimic_sepsis_io.h"
#include "batchirl/data/minari_io.h"
#include "batchirl/env/reference_replay.h"
#include "batchirl/exp/experiment.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/run_settings.h"

namespace batchirl::fuzz {
namespace fs = std::filesystem;

// A scratch directory of this process (targets run one input at a time).
inline const fs::path& scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("batchirl_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

inline fs::path put(const fs::path& path, const uint8_t* data, size_t size) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// Runs read(); batchirl::Error is expected for bad input, everything else propagates.
template <typename F>
int expect_error_or_success(F&& read) {
  try {
    read();
  } catch (const Error&) {
  }
  return 0;
}

inline int d4rl(const uint8_t* d, size_t n) {
  const fs::path p = put(scratch() / "d4rl.hdf5", d, n);
  return expect_error_or_success([&] { read_d4rl(p); });
}

inline int minari(const uint8_t* d, size_t n) {
  const fs::path dir = scratch() / "minari";
  put(dir / "data" / "main_data.hdf5", d, n);
  return expect_error_or_success([&] { read_minari(dir); });
}

inline int csv(const uint8_t* d, size_t n) {
  const fs::path p = put(scratch() / "data.csv", d, n);
  return expect_error_or_success([&] { read_csv(p); });
}

inline int reference_csv(const uint8_t* d, size_t n) {
  const fs::path p = put(scratch() / "reference.csv", d, n);
  return expect_error_or_success([&] { replay_reference_csv("CartPole-v0", p.string()); });
}

inline int mimic_sepsis(const uint8_t* d, size_t n) {
  const fs::path p = put(scratch() / "cohort.csv", d, n);
  return expect_error_or_success([&] { read_mimic_sepsis(p); });
}

// Model files: the network, its metadata and any behaviour model it names (load_policy_file).
inline int model(const uint8_t* d, size_t n) {
  const fs::path p = put(scratch() / "model.h5", d, n);
  return expect_error_or_success([&] { load_policy_file(p); });
}

// A run directory's result.json, beside a valid policy file it may name.
inline int run_json(const uint8_t* d, size_t n) {
  const fs::path run = scratch() / "run";
  static const bool ready = [&] {
    fs::create_directories(run / "policies");
    fs::copy_file(fs::path(BATCHIRL_FUZZ_REPO) / "models/experts/CartPole-v0/model.h5",
                  run / "policies" / "pi_1.h5", fs::copy_options::overwrite_existing);
    return true;
  }();
  (void)ready;
  put(run / "result.json", d, n);
  return expect_error_or_success([&] { load_run_policy(run); });
}

inline int irl_toml(const uint8_t* d, size_t n) {
  const fs::path p = put(scratch() / "irl.toml", d, n);
  return expect_error_or_success([&] { load_irl_config(p); });
}

inline int grid_toml(const uint8_t* d, size_t n) {
  const fs::path p = put(scratch() / "grid.toml", d, n);
  return expect_error_or_success([&] { expand_grid(load_experiment(p)); });
}

struct Target {
  std::string_view name;
  int (*run)(const uint8_t*, size_t);
};

inline const std::vector<Target>& targets() {
  static const std::vector<Target> all = {
      {"d4rl", d4rl},
      {"minari", minari},
      {"csv", csv},
      {"reference_csv", reference_csv},
      {"mimic_sepsis", mimic_sepsis},
      {"model", model},
      {"run_json", run_json},
      {"irl_toml", irl_toml},
      {"grid_toml", grid_toml},
  };
  return all;
}

inline const Target* find_target(std::string_view name) {
  for (const Target& t : targets())
    if (t.name == name) return &t;
  return nullptr;
}

}  // namespace batchirl::fuzz
