// The batch-IRL pipeline from one dataset, with no environment access (except [online_selection],
// off by default and not batch, which rolls the method's checkpoints out in the dataset's env): checks, the run's
// settings as run (config.toml), the train/validation/test split, the method (methods/method.h's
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
  std::string stop_reason;  // batch AL's, or "n/a" without a loop
  int chosen = 0;           // index of the returned policy (-1 = mixture)
  int iterations = 0;       // IRL policies found (π_1..π_n)
  // Action match of the returned policy on the validation episodes (which early stopping and
  // policy selection have seen): for discrete actions top-1 is always defined (the pipeline
  // accepts ≥ 2 actions) and top-3 is none when |A| ≤ 3; for Box actions both are none and the
  // match is the greedy action's squared error (rl/action_match.h). None is null in result.json.
  std::optional<double> validation_top1, validation_top3, validation_action_mse;
  // The same on the test episodes (IrlConfig::test_fraction), which the method never saw; none
  // without test episodes.
  std::optional<double> test_top1, test_top3, test_action_mse;
  double seconds = 0;
};

// Runs config.method on data and writes out_dir (created; files replaced atomically):
//   config.toml (every setting as run), log.txt, result.json (written last: its presence marks a
//   finished run; it lists the train/validation/test episode ids and has validation_top1/3,
//   test_top1/3 and, for Box actions, validation_action_mse and test_action_mse) and whatever the
//   method writes (tril.h5, policies/, history.csv, reward_weights.json, progress.json; see each
//   method's header).
// resume = true continues a killed run in out_dir: the configuration must equal the one recorded
// there, and the method's stages reuse what the killed run finished (methods/stages.h); the run
// is deterministic, so the result equals an uninterrupted one.
// The method sees the dataset less its test episodes and a split of train and validation only
// (MethodContext); the test episodes are used once, for test_top1/3 of the returned policy.
IrlRunSummary run_irl(const Dataset& data, const std::string& data_path, const IrlConfig& config,
                      const std::filesystem::path& out_dir, bool resume = false);

// The settings run_irl would record in config.toml for `config`: every stage's seed derived from
// the run's, the method's own adjustments, every table validated (Error naming the setting).
IrlConfig irl_settings_as_run(const IrlConfig& config);

}  // namespace batchirl
