// The sepsis study's reference policies and ground truth on Sepsis-Sim-v2: the clinician
// (behaviour) policy, the optimal one, and the exact value of any batchirl Policy. Here, not in
// env/, because they join rl's Policy interface with env/sepsis_mdp's exact MDP.
//
// Who sees what. As in Oberst & Sontag's DataGenerator (policy_idx_type = 'full'), the clinician
// acts on the full state, diabetes included, while the recorded data holds only the 7 observed
// levels: the hidden confounding the paper studies. batchirl's Policy acts on the rows it is
// given, so the clinician is a SepsisStatePolicy over env.state() (8 values) and demonstrations are
// recorded with collect_episodes(..., PolicyInput::kState). Learned policies act on
// observations, and their true value is that of the observation policy in the full MDP.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/env/sepsis_mdp.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

// π(·|s) read from a table over the 1440 full states; its input rows are Sepsis-Sim-v2 states
// (hr, sbp, o2, glucose, abx, vaso, vent, diabetic), e.g. env.state() as float. Error on a row
// that is not a state.
class SepsisStatePolicy final : public Policy {
 public:
  SepsisStatePolicy(sepsis::PolicyTable table, std::string name);
  int num_actions() const override { return sepsis::kNumActions; }
  int obs_dim() const override { return sepsis::kStateDim; }
  void probabilities(const RowMatrixF& states, RowMatrixF& probs) const override;
  std::string name() const override { return name_; }
  const sepsis::PolicyTable& table() const { return table_; }

 private:
  sepsis::PolicyTable table_;
  std::string name_;
};

struct SepsisClinicianSettings {
  // The paper's notebook: 1 − ε on the optimal action, ε / 7 on each of the other 7.
  double epsilon = 0.05;
  // The optimum it is soft around: policy iteration on the absorbing full-information MDP, γ 0.99.
  sepsis::PolicyIterationSettings solver;
};

// The optimal policy (policy iteration) and the clinician around it, over full states.
struct SepsisReferences {
  sepsis::PolicyIterationResult optimum;
  sepsis::PolicyTable optimal;    // deterministic
  sepsis::PolicyTable clinician;  // ε-soft around optimal
};
SepsisReferences sepsis_references(const sepsis::SepsisMdp& mdp,
                                   const SepsisClinicianSettings& settings = {});

// The clinician's action draws in a cohort whose episode k starts from reset(seed + k) come from
// seed + this (`batchirl demos --policy clinician`, the grids' clinician cohorts): clear of the
// episodes' reset streams (the env draws during its steps, see RolloutSettings::action_seed) and
// of the mixture draws' seed + 10^9.
inline constexpr uint64_t kSepsisClinicianActionSeedOffset = 2'000'000'000ULL;

// The clinician as a policy on env.state() (solves the MDP: well under a second).
std::shared_ptr<SepsisStatePolicy> make_sepsis_clinician(
    const SepsisClinicianSettings& settings = {});

// The full-state table of an observation policy (obs_dim 7, 8 actions; Error otherwise) acting
// on every one of the 720 observations: greedy = argmax of π(·|o), ties to the lowest index, as
// rollouts act; else π(·|o) itself (rows renormalised in double).
sepsis::PolicyTable sepsis_observation_table(const Policy& policy, bool greedy);

// The exact expected return of an episode (20 steps, γ^t-discounted, γ in [0, 1]) of `policy` as
// batchirl eval acts with it: a uniform RandomPolicy samples, a MixturePolicy follows one greedy
// component per episode (the λ-weighted values), every other policy acts greedily.
double sepsis_true_value(const sepsis::SepsisMdp& mdp, const Policy& policy, double gamma);

// For batchirl eval: true_value_gamma_0.99, true_value_gamma_1 of `policy`, and the same with
// clinician_, optimal_ and random_ prefixes, plus true_value_horizon (20). Exact (no sampling):
// E_{s0}[Σ_{t<20} γ^t r_t] on the enumerated MDP.
nlohmann::json sepsis_true_values_json(const Policy& policy);

// The 720 Sepsis-Sim-v2 observations as float rows (levels), in sepsis::obs_index order.
RowMatrixF sepsis_observation_rows();

// r(o, a) = wᵀφ(o, a) for every observation × action (kNumObsStates × kNumActions, rows by
// obs_index): a learned reward as sepsis::value_iteration takes it. Error if φ does not fit
// Sepsis-Sim-v2 or w is not φ's dimension.
RowMatrixD sepsis_reward_table(const FeatureMap& phi, const Eigen::VectorXd& w);

// The probabilities that an episode under `policy` ends in death and in discharge within `horizon`
// steps (the rest is still in treatment when the time limit cuts it), from the start distribution.
struct SepsisOutcomes {
  double death = 0, discharge = 0;
};
SepsisOutcomes sepsis_outcomes(const sepsis::SepsisMdp& mdp, const sepsis::PolicyTable& policy,
                               int horizon = sepsis::kHorizon);

// Reward transfer in the true dynamics: value iteration (discount gamma, in [0, 1)) on `reward`
// alone, then the exact true value (20 steps, γ 0.99 and γ 1, as sepsis_true_values_json) of its
// greedy policy. The table is first divided by its largest |r| (a positive factor changes no
// optimal policy; value iteration's tolerance is then in units of that maximum); an all-zero
// table makes every action tie, and value iteration's ties go to action 0. Like the optimal policy,
// the greedy policy acts on the full state (value iteration solves the full MDP). JSON:
// transfer_value_gamma_0.99, transfer_value_gamma_1, transfer_death and transfer_discharge (the
// greedy policy's sepsis_outcomes within 20 steps), transfer_vi_iterations, transfer_vi_gamma.
nlohmann::json sepsis_transfer_values_json(const sepsis::SepsisMdp& mdp, const RowMatrixD& reward,
                                           double gamma = 0.99);

}  // namespace batchirl
