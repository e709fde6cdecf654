// The stages the methods share, each a plain call: π0 (TRIL or BC), the linear reward wᵀφ, one
// offline-solver call, and batch apprenticeship learning (Algorithm 3). Resume wraps the stages
// here — a stage whose output a killed run already wrote to the run directory is reloaded instead
// of recomputed — so the methods read as their data path and nothing else.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batchirl/il/q_network_training.h"
#include "batchirl/il/tril.h"
#include "batchirl/irl/batch_al.h"
#include "batchirl/methods/method.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/offline_dqn.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl {

// The episodes a TRIL/BC network trains on: the run's split, or under [tril] stopping = "fixed"
// or "kfold" (nothing is selected on the run's validation episodes; kfold folds them itself)
// every episode the method sees as both train and validation (flagged overlapping), so small data
// loses none of its episodes to validation.
// Returns ctx.split itself, or that union built in `storage` (no copy of the run's split).
const Split& fit_split(const MethodContext& ctx, Split& storage);

// π0: TRIL, or BC (TRIL with λ = 0), on the dataset with the run's TRIL settings. Written to
// <run>/<file>; on resume an existing file is loaded instead of training again.
struct Pi0 {
  il::TrilModel model;
  std::shared_ptr<const il::TrilPolicy> policy;
  std::string file;  // relative to the run directory
};
Pi0 pi0_stage(const MethodContext& ctx, bool bc, const std::string& file = "tril.h5");

// A method whose answer is π0 itself (tril, bc): the result naming π0's file, with π0's
// training record under `key` (record_pi0_training) and its online selection, if it had one.
MethodResult pi0_result(const MethodContext& ctx, const Pi0& pi0, const char* key);
// result.json's record of how π0 trained: extra[key] = training_record(...), and extra["kfold"]
// (the curve and the count chosen) when it was trained with stopping = "kfold".
void record_pi0_training(const Pi0& pi0, const char* key, nlohmann::json& extra);

// result.json's "bc" / "tril": how π0's training ended. best_iteration 0 means no evaluation
// (validation, or k-fold's mean) beat the untrained network, so the returned policy is the
// initialisation: a fallback, named as such (returned_untrained; exp/report.cc counts it).
nlohmann::json training_record(int64_t iterations_run, int64_t best_iteration, double best_val,
                               const char* val_key);

// A TRIL model trained next to a BC π0 for its φ (the baselines with features = "tril").
il::TrilModel tril_features_stage(const MethodContext& ctx, const std::string& file);

// r(s,a) = wᵀφ(s,a) over the run's two splits, for the offline solver: from φ precomputed for every
// transition (phi_train / phi_val), or computed chunk by chunk when they are null (large bases).
rl::RewardFn linear_reward(const FeatureMap& phi, const Eigen::VectorXd& w, const Split& split,
                           const RowMatrixD* phi_train, const RowMatrixD* phi_val);

struct SolveResult {
  std::shared_ptr<const Policy> acting;  // support-constrained by π0 when bcq_threshold > 0
  int64_t iterations = 0;
};
// One offline Double DQN solve on `reward` with behaviour model π0, saved to <run>/<file>.
SolveResult solve_stage(const MethodContext& ctx, const Pi0& pi0, const rl::RewardFn& reward,
                        uint64_t seed, const std::string& file, nlohmann::json meta);

// μ^π of a candidate (already scaled by 1 − γ); iteration i = 0 is π0.
using MuOfPolicy = std::function<Eigen::VectorXd(const Policy&, int iteration)>;

// The loop's first policy: π0 itself (the thesis), or another start (an ablation: BC, uniform).
// `file` is its policy file relative to the run directory ("" for the uniform policy, which has
// none; such a start cannot be part of a returned mixture).
struct LoopStart {
  std::shared_ptr<const Policy> policy;
  std::string file;
};

// The contrast policies of config.al.contrast with their μ (already scaled): the uniform random
// policy, by the caller's off-policy estimator (`estimate`), or by rollouts in TRIL's transition
// model (`imagine`, from a method that has one: empty → Error naming the setting); kAuto picks
// between the two by terminated_share(ctx.split.train) (batch_al.h says why).
using MuEstimate = std::function<Eigen::VectorXd(const Policy&)>;
// The share of d's episodes whose last transition is terminated (0 for no episodes).
double terminated_share(const Dataset& d);
std::vector<BatchAlProblem::ContrastMu> contrast_stage(const MethodContext& ctx,
                                                       const MuEstimate& estimate,
                                                       const MuEstimate& imagine = {});

// Batch apprenticeship learning from `start` against problem.mu_expert (thesis Algorithm 3, with
// config.al's stop rule and contrasts), the solver constrained to `behavior`'s support: each
// iteration's μ and policy are recorded in progress.json as they finish (resume reuses them);
// writes history.csv and reward_weights.json and returns the final policy with its result.json
// fields (stop_reason, chosen, mu_expert, history, tolerance, support, final_policy).
MethodResult apprenticeship_stage(const MethodContext& ctx, const Pi0& behavior,
                                  const LoopStart& start, const FeatureMap& phi,
                                  const RowMatrixD* phi_train, const RowMatrixD* phi_val,
                                  const BatchAlProblem& problem, const MuOfPolicy& mu_of);

// A Q-network method's recovered reward on a split (r(s,·) = Q(s,·) minus a term of s′ alone, so
// r(s,b) − r(s,a) = Q(s,b) − Q(s,a)): its mean on the expert's actions and on the other actions,
// a check that r ranks what the expert did first. r_expert[i] = r(s_i, a_i); q = Q(s_i,·).
struct RewardRanking {
  double expert_action = 0, other_actions = 0;
};
RewardRanking reward_ranking(const Dataset& d, const RowMatrixF& q,
                             const std::vector<double>& r_expert);

// A vector as a JSON list of numbers.
nlohmann::json vector_json(const Eigen::VectorXd& v);

// Online selection for a Q-network learner (IrlConfig::online_selection; not batch): every
// `every` steps the network's greedy policy is rolled out through ctx.online. Off (every 0) when
// the run does not ask for it.
il::QSelection q_online_selection(const MethodContext& ctx);
// result.json's "online_selection" for a run that used it (nothing otherwise): the settings, each
// evaluation's step and mean return, the returned network's step, its return in selection (the
// number IQ-Learn's reference logs as its result) and the simulator steps it took.
void record_online_selection(const MethodContext& ctx, const il::QTrainingHistory& h,
                             MethodResult& r);
// The same for bc and tril (their π0 network, with tril.stopping = "fixed"): every `every`
// iterations the action head's greedy policy is rolled out. Off without ctx.online.
il::QSelection pi0_online_selection(const MethodContext& ctx, const std::string& label);
// bc's and tril's MethodSpec::configure check: online selection replaces early stopping, so it
// needs tril.stopping = "fixed" (Error otherwise, before any work).
void check_pi0_online_selection(const IrlConfig& c);
void record_online_selection(const MethodContext& ctx, const il::TrilHistory& h, MethodResult& r);

}  // namespace batchirl
