// Experiment grids (thesis §4.5.1, Figure 4.5.1): environments × demonstration sizes × methods ×
// [variants ×] seeds, one batch-IRL run per cell, each evaluated by simulator rollouts against the
// expert and a random policy on the same start states, plus top-1/top-3 action match on held-out
// expert episodes, and optionally the reward transfer of the cell's learned reward ([transfer]).
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/exp/cluster.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/gmmil.h"

namespace batchirl {

// Start-state rule. Trial (seed) s owns the Gymnasium seeds [s·kTrialSeedStride, (s+1)·stride);
// inside that block demonstration episode k starts from reset(block + demos_seed + k), evaluation
// episode k from reset(block + eval_seed + k) and held-out episode k from
// reset(block + heldout_seed + k). The three ranges must not overlap (checked). A variant with
// [online_selection] (not batch) selects from reset(block + start_seed) on, inside a range of
// kOnlineSelectionSeeds that must not overlap them either; the cell's end_seed is that range's
// end, so a selection that would pass it stops with an error.
inline constexpr uint64_t kTrialSeedStride = 1'000'000;
inline constexpr uint64_t kOnlineSelectionSeeds = 100'000;

struct GridDemoSettings {
  uint64_t seed = 0;  // offset of the demonstrations inside a trial's seed block
  // Held-out expert episodes for top-1/top-3 (never seen by any learner).
  int heldout_episodes = 10;
  uint64_t heldout_seed = 900'000;
  // How the expert acts in the demonstrations (the held-out episodes too): "greedy" (default), or
  // "softmax", a ~ softmax(Q/tau) from a Q-network expert, as the strict-batch protocol's
  // stochastic experts (IQ-Learn; `batchirl demos --policy softmax`). Its action draws use a
  // stream apart from the reset seeds (rl/softmax_q_policy.h kSoftmaxActionSeedOffset).
  std::string policy = "greedy";
  double tau = 0.0;  // softmax temperature, > 0 with "softmax" (0 otherwise)
  // Every subsample-th step of each demonstration episode is kept (each with its own s′ and its
  // original time step), as `demos --subsample`; the held-out episodes stay whole. 1 = all.
  int subsample = 1;
  // The position in [0, subsample) of the first kept step (t = o, o + K, ...; data/dataset.h
  // subsample_episodes). 0 is the protocol's (IQ-Learn's and EDM's t = 0, K, ...); another offset
  // keeps the same number of steps from the other phase, to measure how much a small-N result
  // depends on which steps were kept (results/strict-batch/, "Why N = 1 is the data").
  int subsample_offset = 0;
  // Keep only demonstration episodes whose return is >= min_return ("at the expert's level", as
  // the strict-batch protocol's expert data), running further start seeds of the trial's block,
  // at most kMinReturnAttempts per episode needed (`batchirl demos --min-return`). NaN (the
  // default, null in JSON) keeps every episode. The held-out episodes are not filtered.
  double min_return = std::numeric_limits<double>::quiet_NaN();
  // false: each cell's data is (s, a)-only (no s'), as EDM's protocol keeps (Dataset::
  // has_next_observations); only methods that read no s' may be listed (bc, edm, random, gmmil).
  // The recorded demonstrations and the held-out episodes keep theirs.
  bool keep_next = true;
  // Prepared demonstrations in place of recording them: a path template in which {env} and {seed}
  // stand for the env id and the trial, e.g. "prepared/{env}/trial-{seed}.h5" (any format
  // load_dataset reads; relative to the working directory, as out and experts_dir). Trial s's
  // cells take the first n episodes of its file (a template without {seed} gives every trial the
  // same episodes), copied into <out>/demos/ with the file's fingerprint; subsample and keep_next
  // apply as to a recording. The held-out episodes are still recorded from the expert. Empty
  // (the default): record. Not with min_return (filter when preparing the files).
  std::string files;
};
// [demos] files with {env} and {seed} filled in.
std::filesystem::path prepared_demos_path(const GridDemoSettings& demos, const std::string& env,
                                          uint64_t seed);
// Episodes run per demonstration episode needed under [demos] min_return, at most.
inline constexpr int kMinReturnAttempts = 20;

struct GridEvalSettings {
  int episodes = 100;       // thesis: 100 evaluation episodes
  uint64_t seed = 500'000;  // offset inside the trial's seed block
};
// Reward transfer of every cell whose method learns a reward (methods/run_reward.h), after its
// evaluation: an online Double DQN trained in the simulator on the reward alone, evaluated on the
// true return (exp/transfer.h, as `batchirl transfer`). Evaluation episode k starts from
// reset(block + seed + k); the DQN's own training and greedy-check episodes start from its seed
// + 1e6 and + 2e6 (rl/online_dqn.h), outside the trial's block: it is an online learner with the
// simulator anyway, so only where its evaluation starts is part of the seed rule.
struct GridTransferSettings {
  std::vector<std::string> rewards;  // subset of learned, random, zero; empty = no transfer
  int episodes = 100;                // true-return evaluation episodes
  int64_t steps = 0;                 // online DQN env steps; 0 = the env's expert preset
  uint64_t seed = 700'000;           // offset inside the trial's seed block
};

// Off-policy evaluation of every cell's returned policy from data alone (exp/ope.h, `batchirl
// ope`), recorded next to its true value: on the trial's held-out expert episodes for simulator
// envs (never seen by the run; recorded reward), on the run's test patients for a clinician
// cohort or a --data grid. WIS uses the run's π0 as the behaviour model and is skipped (with
// the reason recorded) where the run has none.
struct GridOpeSettings {
  std::vector<std::string> estimators;  // subset of fqe, wis; empty = no OPE column
  int64_t iterations = 20000;           // FQE steps (FqeSettings' default)
  uint64_t seed = 800'000;              // offset inside the trial's seed block
};

// Offsets inside [0, kTrialSeedStride), counts in [1, kTrialSeedStride / 2] (Error naming the
// field).
void validate(const GridDemoSettings& s);
void validate(const GridEvalSettings& s);
void validate(const GridTransferSettings& s);
void validate(const GridOpeSettings& s);
BATCHIRL_SETTINGS(GridDemoSettings, seed, heldout_episodes, heldout_seed, policy, tau, subsample,
                  subsample_offset, min_return, keep_next, files)
BATCHIRL_SETTINGS(GridEvalSettings, episodes, seed)
BATCHIRL_SETTINGS(GridTransferSettings, rewards, episodes, steps, seed)
BATCHIRL_SETTINGS(GridOpeSettings, estimators, iterations, seed)

// The reward kinds a [transfer] table may list, in report order.
inline const std::vector<std::string>& transfer_reward_kinds() {
  static const std::vector<std::string> kinds{"learned", "random", "zero"};
  return kinds;
}

struct ExperimentConfig {
  std::vector<std::string> envs;
  std::vector<int> sizes;  // demonstration episodes
  std::vector<std::string> methods;
  std::vector<uint64_t> seeds;
  // Expert model per environment; default <experts_dir>/<env>/model.h5 (relative to the working
  // directory, like `batchirl demo`).
  std::string experts_dir = "models/experts";
  std::map<std::string, std::string> experts;
  GridDemoSettings demos;
  GridEvalSettings eval;
  GridTransferSettings transfer;
  GridOpeSettings ope;
  nlohmann::json irl = nlohmann::json::object();  // the [irl] table, as irl_config_from_json reads
  // [variants.<name>] tables: [irl]-style overrides merged over [irl] (JSON merge patch), one more
  // grid axis. Empty: no variant axis (cells as before). Ordered by name.
  std::map<std::string, nlohmann::json> variants;
  // A variant's own `methods = [...]` key: the methods it applies to (absent = every method). A
  // method no variant applies to runs once, without a variant. Not part of the override.
  std::map<std::string, std::vector<std::string>> variant_methods;
  // The variants that apply to method, by name ({""} when none: one cell without a variant).
  std::vector<std::string> variants_of(const std::string& method) const;
  // The [gmmil] table (il/gmmil.h GmmilSettings, seed excepted: set per cell) of the cells whose
  // method is gmmil (kGmmilMethod), as written; empty = the defaults.
  nlohmann::json gmmil = nlohmann::json::object();
  std::string out;     // default output directory ("" = runs/<file stem>)
  std::string source;  // file name, for messages
  // A prepared dataset instead of a simulator (`batchirl experiment --data FILE`, use_dataset):
  // "" = none. With one, envs holds a single label (the dataset's env_id, else the file's stem),
  // sizes its episode count, and each cell runs on the whole file, split by patient (episode)
  // into train / validation / test with [irl] test_fraction and the cell's seed.
  std::string data;

  // The expert model file of env; Sepsis-Sim-v2 defaults to "clinician" (kClinicianExpert).
  std::string expert_path(const std::string& env) const;
  // Settings every cell shares (not the grid's axes): an output directory holds one of these.
  // [transfer] joins only when it lists rewards, so directories made before it stay reusable.
  nlohmann::json shared_settings() const;
  nlohmann::json to_json() const;
};

// The expert name of the Sepsis-Sim-v2 behaviour policy (eval/sepsis.h), not a model file: its
// cohorts are recorded with the clinician acting on the full state and sampling its actions.
// Such a grid has no held-out recordings: its test set is the [irl] test_fraction of each
// cohort's patients (required > 0), and its cells are evaluated exactly, not by rollouts
// (run_cell).
inline constexpr const char* kClinicianExpert = "clinician";
bool uses_clinician(const ExperimentConfig& config, const std::string& env);

// The expert name of the navigation task's hand-crafted expert (il/hypercube.h), not a model
// file, and the default of every HypercubeNav-* env: it alternates right and up and acts on the
// true state, so the grid's evaluation rolls it out on the state (observation noise never
// reaches it; EvalSettings::expert_acts_on_state). Its demonstrations record observations.
inline constexpr const char* kHandCraftedExpert = "hand-crafted";
bool uses_hand_crafted_expert(const ExperimentConfig& config, const std::string& env);

// The one method a grid may list that is not a batch method: GMMIL (thesis ch. 5) learns in the
// simulator, so it is not in the method registry (methods/method.h, whose methods never see an
// environment). Its cells run il::run_gmmil on the cell's demonstrations with the [gmmil] table
// and the cell's seed, then are evaluated like every other cell (greedy, on the same starts).
// It takes no [irl] and no variants (a grid listing it has no [variants]), learns no reward
// ([transfer] skips it), and needs a simulator (no --data grids, no clinician cohorts).
inline constexpr const char* kGmmilMethod = "gmmil";

// Parses and checks everything up front (unknown keys, unknown env or method, empty or repeated
// lists, non-positive sizes, overlapping seed ranges, a bad [irl], [transfer] or variant table, a
// variant name that is not an identifier), naming source and field.
ExperimentConfig experiment_from_json(const nlohmann::json& j, const std::string& source);
ExperimentConfig load_experiment(const std::filesystem::path& toml_path);
// Writes out/experiment.json: the shared settings ([irl], [demos], [eval], [transfer]; they
// must match an existing record, else an error naming the file) and the union of the axes with
// it. Envs are an axis: a grid over fewer envs may reuse the directory, but an env keeps its
// expert.
void record_experiment(const ExperimentConfig& config, const std::filesystem::path& out);
// Checks that every expert model file exists (separate so that parsing needs no files).
void check_experts_exist(const ExperimentConfig& config);
// Points the grid at a prepared dataset (any format load_dataset reads, a mimic_sepsis cohort
// included): envs and sizes are replaced (see ExperimentConfig::data), nothing is recorded and
// nothing is evaluated in a simulator. Error if the file does not load or if [irl] (or a
// variant) has test_fraction 0: the table's action match is on test patients.
void use_dataset(ExperimentConfig& config, const std::filesystem::path& file);

struct Cell {
  int index = 0;  // position in expand_grid's order
  std::string env;
  int n = 0;  // demonstration episodes
  std::string method;
  uint64_t seed = 0;
  std::string variant;  // "" without a variant axis
  // <env>/<n>/<method>[@<variant>]/seed-<seed>, relative to the output directory.
  std::filesystem::path relative_dir() const;
};

// Every cell, ordered env, then size, then method, then variant (by name), then seed (each as
// listed).
std::vector<Cell> expand_grid(const ExperimentConfig& config);
// The IRL settings of one cell: [irl], merged with the cell's variant, with its method and seed.
IrlConfig cell_irl_config(const ExperimentConfig& config, const Cell& cell);
// The GMMIL settings of one cell: [gmmil] with the cell's seed, quiet.
il::GmmilSettings cell_gmmil_settings(const ExperimentConfig& config, const Cell& cell);

// Cached expert episodes of one (env, seed): demonstrations (the largest size; a cell of size n
// uses the first n) and held-out episodes, under <out>/demos/<env>/.
std::filesystem::path demos_path(const std::filesystem::path& out, const std::string& env,
                                 uint64_t seed);
std::filesystem::path heldout_path(const std::filesystem::path& out, const std::string& env,
                                   uint64_t seed);
// Records both files unless a cache made by the same rule with enough episodes is there.
void prepare_demos(const ExperimentConfig& config, const std::filesystem::path& out,
                   const std::string& env, uint64_t seed);

// Runs one cell into a temporary sibling directory, evaluates it (a clinician or dataset cell: no
// rollouts; mean_return, normalized_return and the other rollout fields are null, test_top1/3 are
// the run's on its test patients, test_patients counts them, and a Sepsis-Sim-v2 cell adds
// "sepsis": the exact true values of sepsis_true_values_json and, for a method that learns a
// reward, transfer_value_gamma_0.99/1 of value iteration on it in the true MDP and the same for a
// random unit w on the same φ, random_w_transfer_value_gamma_0.99/1; eval/sepsis.h), runs the
// [transfer] rewards if its method learns one (eval.json "transfer": {kind: {mean_return,
// std_return, normalized_return, expert_return, random_return, steps, seed, seconds}}), writes
// eval.json last, and renames it into place (so a cell directory with eval.json is always
// complete). Returns eval.json's content.
nlohmann::json run_cell(const ExperimentConfig& config, const std::filesystem::path& out,
                        const Cell& cell);
// A cell is done when its eval.json exists and its config.toml records the settings this grid
// would run it with now (irl_settings_as_run of cell_irl_config): a cell made with other settings
// (an edited [irl] table, or a batchirl whose defaults changed) is stale and runs again, so one
// grid directory never mixes results of two configurations.
enum class CellState { kTodo, kDone, kStale };
// Removes what killed runs of this grid left in out: the cells' ".<name>.partial.<pid>"
// directories (call only while holding the grid's lock).
void remove_partial_cells(const ExperimentConfig& config, const std::filesystem::path& out);
struct CellStatus {
  CellState state = CellState::kTodo;
  std::string differs;  // kStale: the first setting that differs ("/al/contrast"), or why
};
CellStatus cell_status(const ExperimentConfig& config, const std::filesystem::path& out,
                       const Cell& cell);
bool cell_done(const ExperimentConfig& config, const std::filesystem::path& out, const Cell& cell);

struct ExperimentOptions {
  std::filesystem::path out;  // "" = config.out, else runs/<stem of config.source>
  int jobs = 1;               // local processes (must be 1 under MPI: use more ranks instead)
  bool quiet = false;         // no progress line
  bool report = true;         // write summary.csv and the figure at the end (rank 0)
};

struct ExperimentResult {
  std::filesystem::path out;
  int cells = 0;    // in the grid
  int skipped = 0;  // already done (by any rank)
  int ran = 0;      // run by this process
  int failed = 0;   // cells without eval.json at the end
  double seconds = 0;
};

// Prepares demonstrations, runs this rank's share of the cells not yet done (cell i on rank
// i % size), waits for every rank, and on rank 0 writes the report. Throws Error if any cell is
// missing at the end (after writing the report of those that finished).
ExperimentResult run_experiment(const ExperimentConfig& config, const ExperimentOptions& options,
                                Cluster& cluster);

}  // namespace batchirl
