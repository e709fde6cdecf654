// The batch-IRL pipeline from one dataset, with no environment access: checks, the run's
// settings as run (config.toml), the train/validation split, the method (methods/method.h's
// registry: tril+dsfn, tril, bc, lstd-mu, scirl, random, ...) and result.json. What a method does
// lives in its own file under methods/; this file only frames it.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "batchirl/data/dataset.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/run_settings.h"

namespace batchirl {

struct IrlRunSummary {
  std::string method;
  std::string stop_reason;                          // batch AL's, or "n/a" without a loop
  int chosen = 0;                                   // index of the returned policy (-1 = mixture)
  int iterations = 0;                               // IRL policies found (π_1..π_n)
  // Held-out action match of the returned policy: top-1 is defined for every dataset the
  // pipeline accepts (≥ 2 actions); top-3 is none when |A| ≤ 3 (null in result.json).
  double validation_top1 = 0;
  std::optional<double> validation_top3;
  double seconds = 0;
};

// Runs config.method on data and writes out_dir (created; files replaced atomically):
//   config.toml (every setting as run), log.txt, result.json (written last: its presence marks a
//   finished run) and whatever the method writes (tril.h5, policies/, history.csv,
//   reward_weights.json, progress.json; see each method's header).
// resume = true continues a killed run in out_dir: the configuration must equal the one recorded
// there, and the method's stages reuse what the killed run finished (methods/stages.h); the run
// is deterministic, so the result equals an uninterrupted one.
IrlRunSummary run_irl(const Dataset& data, const std::string& data_path, const IrlConfig& config,
                      const std::filesystem::path& out_dir, bool resume = false);

}  // namespace batchirl
