// Feature expectations outside DSFN: the expert's empirical μ_E = (1/E) Σ_e Σ_t γ^t φ(s_t,a_t)
// (Abbeel & Ng 2004; thesis §4.2.1), each episode discounted from its own t = 0 (the authors'
// code used the global index, notes §1.5), and Monte-Carlo μ of a policy in a simulator, the
// reference for tests and diagnostics (the only place here that touches an environment).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "batchirl/core/settings.h"
#include "batchirl/core/types.h"
#include "batchirl/data/dataset.h"
#include "batchirl/env/env.h"
#include "batchirl/irl/mu_model.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl::irl {

// How μ_E treats an episode that ends by truncation (time limit, file end).
enum class ExpertMuMode {
  // The plain definition: the sum stops at T. A DSFN μ^π bootstraps past T (infinite horizon),
  // so for π ≈ π_E the two differ by ≈ γ^T·μ(s_T) (γ^200 ≈ 0.13 on CartPole-v0): a bias that
  // max-margin reads as a feature-expectation gap.
  kEmpirical,
  // Adds γ^T·Σ_a π̂(a|s_T)·μ(s_T,a) for every truncated (and not terminated) episode, from a
  // μ-model (DSFN or LSTD-μ) fitted for an estimate π̂ of the expert (e.g. TRIL's π0): μ_E then
  // has the same infinite-horizon meaning as every μ^π of that estimator. Terminated episodes are
  // unchanged.
  kEmpiricalBootstrapped,
};

BATCHIRL_ENUM(ExpertMuMode, {ExpertMuMode::kEmpirical, "empirical"},
              {ExpertMuMode::kEmpiricalBootstrapped, "empirical_bootstrapped"})

struct ExpertMuSettings {
  double gamma = 0.99;
  ExpertMuMode mode = ExpertMuMode::kEmpirical;
};

// E × d: row e = Σ_{t=0}^{T_e−1} γ^t φ(s_t,a_t) of episode e, plus the bootstrap tail in
// kEmpiricalBootstrapped mode. With a time index (data.time_index: subsampled episodes) the sum
// runs over the stored transitions j with γ^(t_j − t_0)·Σ_{k<g_j} γ^k, t the original step, t_0
// the episode's first (0 for a subsampled recording) and g_j the gap to the next stored step:
// each kept step stands for the skipped steps after it, so the row estimates the whole
// episode's sum (the kept terms alone are ≈ 1/K of it, against a μ^π that DSFN learns in full
// from the one-step transitions). The last stored step covers 1 step (it ends its episode; a
// trailing fragment of fewer than K unrecorded steps is not extrapolated). The tail is
// γ^(t_last + 1 − t_0)·μ(s′_last). Discounting from the episode's first stored step keeps μ_E
// on the same footing as every μ^π, which μ-models read out at each episode's first state. model
// and policy are required (and only read) in that mode; the model's gamma must equal
// settings.gamma. Errors: empty or continuous-action data, dims that disagree between data, phi,
// model and policy, gamma ∉ [0,1).
RowMatrixD episode_feature_sums(const Dataset& data, const FeatureMap& phi,
                                const ExpertMuSettings& settings = {},
                                const MuModel* model = nullptr, const Policy* policy = nullptr);
// μ_E: the mean of those rows, every episode weighted equally.
Eigen::VectorXd expert_feature_expectations(const Dataset& data, const FeatureMap& phi,
                                            const ExpertMuSettings& settings = {},
                                            const MuModel* model = nullptr,
                                            const Policy* policy = nullptr);

struct MonteCarloSettings {
  double gamma = 0.99;
  // 0: each rollout ends when the environment terminates or truncates (the empirical
  // definition). > 0: the time limit is ignored and a rollout ends at termination or after
  // `horizon` steps, i.e. the infinite-horizon μ up to a tail of at most γ^horizon·max‖φ‖/(1−γ).
  int horizon = 0;
  bool stochastic = true;      // sample a ~ π(·|s) (true) or act greedily (argmax, lowest index)
  int rollouts_per_start = 1;  // averaged; > 1 only helps with a stochastic π or environment
  uint64_t seed = 0;           // action draws (Pcg64)
};

// μ^π: the mean over rollouts from reset(seed) for each seed of Σ_t γ^t φ(s_t,a_t), a_t ~ π.
Eigen::VectorXd monte_carlo_mu_from_seeds(Env& env, const Policy& pi, const FeatureMap& phi,
                                          std::span<const uint64_t> reset_seeds,
                                          const MonteCarloSettings& settings = {});
// μ^π from given internal simulator states (rows of env.state()), elapsed step count 0.
Eigen::VectorXd monte_carlo_mu_from_states(Env& env, const Policy& pi, const FeatureMap& phi,
                                           const RowMatrixD& states,
                                           const MonteCarloSettings& settings = {});
// μ^π(s,a) (n × d): from state i take actions[i] first, then follow π.
RowMatrixD monte_carlo_mu_sa(Env& env, const Policy& pi, const FeatureMap& phi,
                             const RowMatrixD& states, std::span<const int32_t> actions,
                             const MonteCarloSettings& settings = {});

}  // namespace batchirl::irl
