// The whole batch-IRL data path from one dataset, with no environment access:
//   dataset → split (70/30 by episodes) → TRIL (π0, φ) → μ_E → batch apprenticeship learning
//   { DSFN μ^{π_i} → max-margin w → offline Double DQN on r = wᵀφ → π_{i+1} } → run directory.
// Methods: "tril+dsfn" (all of it), "tril" (π0 alone) and "bc" (TRIL with λ = 0); the thesis's
// baselines (§4.5.1): "lstd-mu" (LSTD-μ in place of DSFN, same loop and solver), "scirl"
// (irl/scirl.h) and "random" (no training).
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/data/dataset.h"
#include "batchirl/il/tril.h"
#include "batchirl/irl/batch_al.h"
#include "batchirl/irl/dsfn.h"
#include "batchirl/irl/feature_expectations.h"
#include "batchirl/irl/lstd_mu.h"
#include "batchirl/irl/scirl.h"
#include "batchirl/rl/dqn_settings.h"

namespace batchirl {

enum class IrlMethod { kTrilDsfn, kTril, kBc, kLstdMu, kScirl, kRandom };
const char* to_string(IrlMethod m);
IrlMethod parse_irl_method(const std::string& name);  // Error listing the known methods

// Settings of the lstd-mu and scirl baselines (the [baseline] table).
struct BaselineConfig {
  // "basis" (default): the hand-made basis of irl/basis_feature_map.h for the dataset's env_id,
  // fitted on states drawn uniformly from its observation box with the run's seed, as the thesis
  // ran the control tasks (no TRIL warm start). "tril": TRIL's φ (IrlConfig::features mode), the
  // thesis's warm start for the sepsis study.
  std::string features = "basis";
  // π0 of the loop, which is also the offline DQN's behaviour model (support constraint) and
  // SCIRL's stand-in for the expert's next action at truncated episode ends: "bc" (default;
  // behaviour cloning, so the baselines use nothing of TRIL) or "tril" (the authors' code).
  std::string pi0 = "bc";
  irl::LstdMuSettings lstd;  // γ 0.99, ε 0.01; also SCIRL's LSTD-μ (scirl.lstd is ignored)
  irl::ScirlSettings scirl;  // classifier settings; seed set from the run's seed
};

struct IrlConfig {
  IrlMethod method = IrlMethod::kTrilDsfn;
  uint64_t seed = 0;            // every stage's seed derives from it (see irl_pipeline.cc)
  double train_fraction = 0.7;  // thesis: 70/30 split by whole episodes
  il::TrilFeatureMode features = il::TrilFeatureMode::kTrunkOnehot;
  // kEmpiricalBootstrapped by default: the per-episode discounted sum from each episode's t = 0,
  // plus γ^T·μ̂(s_T) (DSFN of π0) for episodes cut by the time limit, so μ_E has the same infinite
  // horizon as DSFN's μ^π (plain empirical μ_E is 13–14% short on CartPole-v0, where every expert
  // episode is truncated at 200 steps; γ^200 ≈ 0.13). Terminated episodes are unchanged.
  irl::ExpertMuMode expert_mu = irl::ExpertMuMode::kEmpiricalBootstrapped;
  il::TrilSettings tril;
  irl::DsfnSettings dsfn;
  rl::OfflineDqnSettings dqn = default_offline_dqn();
  BatchAlSettings al;
  BaselineConfig baseline;
  bool quiet = false;  // progress lines on stderr

  // Offline-DQN defaults for the IRL loop: Table 4.5.3 (30 000 iterations, stop at validation
  // TD loss 1e-2), no progress line per solve.
  static rl::OfflineDqnSettings default_offline_dqn();
};

// Every field, as JSON / TOML (the run directory's config.toml), and back. Unknown keys are
// errors naming the key; missing keys keep their defaults.
nlohmann::json to_json(const IrlConfig& c);
IrlConfig irl_config_from_json(const nlohmann::json& j, const std::string& where);
IrlConfig load_irl_config(const std::filesystem::path& toml_path);

struct IrlRunSummary {
  std::string method;
  std::string stop_reason;                          // batch AL's, or "n/a" for tril/bc
  int chosen = 0;                                   // index of the returned policy (-1 = mixture)
  int iterations = 0;                               // IRL policies found (π_1..π_n)
  double validation_top1 = 0, validation_top3 = 0;  // of the returned policy
  double seconds = 0;
};

// Runs the pipeline and writes out_dir (created; existing files replaced atomically):
//   config.toml, result.json, history.csv, reward_weights.json, tril.h5 (π0 and φ),
//   policies/pi_<j>.h5 (j ≥ 1), log.txt.
// lstd-mu: the same files (tril.h5 is π0: BC unless baseline.pi0 = "tril"; with
//   baseline.features = "tril" and a BC π0, TRIL's φ is tril_features.h5).
// scirl: tril.h5 (π0), policies/scirl_classifier.json (the decision rule, the final policy),
//   policies/scirl_dqn.h5 (offline DQN on the SCIRL reward), reward_weights.json; result.json
//   records both policies under "policies" with their validation top-1.
// random: config.toml, result.json, log.txt. No environment is created by any method.
// resume = true continues a killed run in out_dir: the configuration must equal the one recorded
// there; TRIL/BC is reloaded from tril.h5, and each IRL iteration whose μ and policy were recorded
// in progress.json is reused instead of recomputed (the run is deterministic, so the result equals
// an uninterrupted one).
IrlRunSummary run_irl(const Dataset& data, const std::string& data_path, const IrlConfig& config,
                      const std::filesystem::path& out_dir, bool resume = false);

// The policy a run directory returns (result.json's "final_policy"), loaded from its files.
std::shared_ptr<const Policy> load_run_policy(const std::filesystem::path& run_dir);
// Any policy file batchirl writes (TRIL/BC or DQN model, or a SCIRL decision rule .json), by the
// kind recorded in it.
std::shared_ptr<const Policy> load_policy_file(const std::filesystem::path& path);

}  // namespace batchirl
