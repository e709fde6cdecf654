// The settings of one batch-IRL run (`batchirl irl`, one grid cell): which method, the run's seed
// and split, and one table per stage. The tables are by stage, not by method, so that one grid
// [irl] table serves every method of the grid and a run directory's config.toml reads the same
// whatever the method: [tril] TRIL/BC (π0 and φ), [dsfn] DSFN, [dqn] the offline solver, [al]
// the apprenticeship loop, [baseline] LSTD-μ and SCIRL. A method that needs settings of its own
// declares its own table in the method registry (methods/method.h) instead of adding one here.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/core/settings.h"
#include "batchirl/il/tril.h"
#include "batchirl/irl/batch_al.h"
#include "batchirl/irl/dsfn.h"
#include "batchirl/irl/feature_expectations.h"
#include "batchirl/irl/lstd_mu.h"
#include "batchirl/irl/scirl.h"
#include "batchirl/rl/dqn_settings.h"

namespace batchirl {

// Every registered method's own table with its defaults, by table name (methods/method.cc).
nlohmann::json default_method_tables();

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
void validate(const BaselineConfig& b);
BATCHIRL_SETTINGS(BaselineConfig, features, pi0, lstd, scirl)

// Online selection (the [online_selection] table): NOT batch. Every `every` training steps the
// method's current greedy policy is rolled out for `episodes` episodes in the simulator of the
// dataset's env, and the checkpoint with the best mean return is returned (ties to the later one).
// This is how IQ-Learn's reference selects (train_iq.py: 10 episodes every 1 000 steps, the best
// checkpoint saved and its return logged as the result), so it is here to measure how much of a
// published number that selection makes; off (every = 0) by default, and a run that uses it says
// so in result.json ("online_selection", with the env steps it took). Evaluation k of call i
// starts from reset(start_seed + i·episodes + k): fresh start states each time, as the reference's
// one long-lived evaluation env gives, and none shared with the grids' demonstrations (from 0),
// held-out episodes (900 000) or evaluation episodes (500 000 + k). In a grid both seeds are
// offsets in the trial's seed block, so every trial selects on its own start states
// (exp/experiment.h). The Q-network learners (iq-learn, rcal, avril, valuedice, edm) and bc and
// tril (their π0 network, with tril.stopping = "fixed", whose end it replaces) take it
// (MethodSpec::online_selection).
struct OnlineSelectionSettings {
  int64_t every = 0;  // training steps between evaluations; 0 = off (the batch default)
  int episodes = 10;  // rollouts per evaluation (conf/config.yaml eval.eps)
  uint64_t start_seed = 800000;
  // 0: unbounded. Otherwise no selection episode may start at reset(end_seed) or later: the run
  // stops with an error rather than reach another range's start states (a grid sets it).
  uint64_t end_seed = 0;
};
void validate(const OnlineSelectionSettings& s);
BATCHIRL_SETTINGS(OnlineSelectionSettings, every, episodes, start_seed, end_seed)

struct IrlConfig {
  std::string method = "tril+dsfn";  // a name in the method registry (methods/method.h)
  uint64_t seed = 0;                 // every stage's seed derives from it (see the methods)
  double train_fraction = 0.7;       // thesis: 70/30 split by whole episodes
  // Episodes held out of the dataset as a test set the method never sees (data/split.h); 0: none,
  // since the grids and `eval --demos` test on separately recorded held-out expert episodes.
  double test_fraction = 0.0;
  il::TrilFeatureMode features = il::TrilFeatureMode::kTrunkOnehot;
  // kEmpiricalBootstrapped by default: the per-episode discounted sum from each episode's t = 0,
  // plus γ^T·μ̂(s_T) (the μ-model of π0) for episodes cut by the time limit, so μ_E has the same
  // infinite horizon as the estimator's μ^π (plain empirical μ_E is 13–14% short on CartPole-v0,
  // where every expert episode is truncated at 200 steps; γ^200 ≈ 0.13). Terminated episodes are
  // unchanged.
  irl::ExpertMuMode expert_mu = irl::ExpertMuMode::kEmpiricalBootstrapped;
  // tril+dsfn's loop start π0: "tril" (the thesis), "bc" (behaviour cloning) or "uniform" (Abbeel
  // & Ng's random π^(0)). An ablation axis: whatever the start, φ and the solver's behaviour model
  // (support constraint) are TRIL's. "uniform" cannot be returned in a mixture.
  std::string pi0 = "tril";
  il::TrilSettings tril;
  irl::DsfnSettings dsfn;
  rl::OfflineDqnSettings dqn = default_offline_dqn();
  BatchAlSettings al;
  BaselineConfig baseline;
  OnlineSelectionSettings online_selection;  // off by default: not batch (above)
  bool quiet = false;                        // progress lines on stderr
  // Tables of methods that declare their own (MethodSpec::settings), by table name, starting
  // from each such method's defaults, so config.toml records them.
  nlohmann::json method_tables = default_method_tables();

  // Offline-DQN defaults for the IRL loop: Table 4.5.3 (30 000 iterations, stop at validation
  // TD loss 1e-2), support constraint 0.3 on π0, no progress line per solve.
  static rl::OfflineDqnSettings default_offline_dqn();
};
// Known method, train_fraction in (0, 1), test_fraction in [0, 1), λ ≥ 0.
void validate(const IrlConfig& c);
// The stage tables (method_tables are bound through the registry, see irl_config_from_json).
BATCHIRL_SETTINGS(IrlConfig, method, seed, train_fraction, test_fraction, features, expert_mu,
                  quiet, pi0, tril, dsfn, dqn, al, baseline, online_selection)

// Every field as JSON (the run directory's config.toml) and back. Unknown keys, wrong types and
// unknown names are errors naming `where` and the TOML path; missing keys keep their defaults.
nlohmann::json to_json_value(const IrlConfig& c);
IrlConfig irl_config_from_json(const nlohmann::json& j, const std::string& where);
IrlConfig load_irl_config(const std::filesystem::path& toml_path);

}  // namespace batchirl
