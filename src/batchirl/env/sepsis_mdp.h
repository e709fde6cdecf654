// The exact MDP of Sepsis-Sim-v2, enumerated from the simulator's rules (not estimated from
// samples, unlike the paper's pickled matrices), and the exact solvers the study needs: policy
// iteration for the optimal full-information policy, exact policy evaluation, and value
// iteration on an arbitrary reward r(obs, a) (reward transfer with the true dynamics).
//
// Indexing of the absorbing MDP (1442 states): 0..1439 the full states diabetic·720 + obs
// (sepsis::full_index), 1440 death (kDeath), 1441 discharge (kDischarge). A step whose reached
// vitals are terminal (sepsis::reward ≠ 0) goes to death or discharge instead, paying -1 or +1;
// death and discharge stay put and pay 0. Full states whose vitals are themselves terminal are
// never occupied (starts reject them, transitions into them are redirected); their rows are
// still the rules' distribution, so every row sums to 1.
//
// Unlike the paper's notebook, which solves a non-absorbing MDP (terminal vitals keep moving and
// paying on every entry), this is the absorbing MDP the environment's episodes follow.
#pragma once

#include <span>
#include <utility>
#include <vector>

#include "batchirl/core/types.h"
#include "batchirl/env/sepsis_sim.h"

namespace batchirl::sepsis {

constexpr int kDeath = kNumFullStates;
constexpr int kDischarge = kNumFullStates + 1;
constexpr int kNumMdpStates = kNumFullStates + 2;

// One successor of a (state, action): the next MDP state (redirected to kDeath / kDischarge when
// terminal) and its probability.
struct Outcome {
  int next = 0;
  double prob = 0.0;
};

// The distribution of the patient after one step of the rules from p under action (no
// redirection: terminal vitals are kept), as (full index, probability), sorted by index,
// probabilities summing to 1. Enumerates every branch of the draws sample_transition makes.
std::vector<std::pair<int, double>> next_patient_distribution(const Patient& p, int action);

// A stochastic policy over the full states: kNumFullStates rows × kNumActions columns, each row
// a distribution. Policies over observations are lifted (both diabetes rows alike).
using PolicyTable = RowMatrixD;

PolicyTable deterministic_policy(std::span<const int> actions);  // actions[full state]
PolicyTable uniform_policy();
// 1 − ε on actions[s] and ε / 7 on each other action (the paper's physician: ε = 0.05).
PolicyTable epsilon_soft_policy(std::span<const int> actions, double epsilon);
// obs_table: kNumObsStates × kNumActions (rows indexed by sepsis::obs_index).
PolicyTable lift_observation_policy(const RowMatrixD& obs_table);

class SepsisMdp {
 public:
  SepsisMdp();  // enumerates all 1440 × 8 rows (milliseconds)

  // Successors of (s, a), s in [0, kNumMdpStates); absorbing states have one outcome, themselves.
  std::span<const Outcome> outcomes(int s, int a) const;
  // P(next | s, a).
  double transition(int s, int a, int next) const;
  // Expected reward of a step: P(discharge | s, a) − P(death | s, a); 0 at death and discharge.
  double expected_reward(int s, int a) const { return reward_[index(s, a)]; }
  // The start distribution over the 1442 states: the prior restricted to non-terminal full
  // states and renormalised (the whole state is redrawn while terminal); 0 elsewhere.
  const std::vector<double>& initial() const { return initial_; }

 private:
  static int index(int s, int a) { return s * kNumActions + a; }
  std::vector<int> begin_;  // CSR over (s, a): outcomes_[begin_[i] .. begin_[i+1])
  std::vector<Outcome> outcomes_;
  std::vector<double> reward_;
  std::vector<double> initial_;
};

// V^π of the infinite-horizon discounted absorbing MDP, γ in [0, 1): one sparse LU solve of
// (I − γ P_π) V = R_π over the 1442 states.
std::vector<double> evaluate_discounted(const SepsisMdp& mdp, const PolicyTable& policy,
                                        double gamma);
// The same by repeated Bellman backups until no value moves by more than tolerance (for tests).
std::vector<double> evaluate_discounted_iterative(const SepsisMdp& mdp, const PolicyTable& policy,
                                                  double gamma, double tolerance = 1e-12);

// E_{s0 ~ initial}[Σ_{t < horizon} γ^t r_t]: the expected (discounted) return of an episode of
// the environment, whose time limit cuts it at `horizon` steps. Backward recursion over the
// horizon, exact for every γ in [0, 1], γ = 1 included (where the infinite-horizon value is not
// defined: some policies never reach death or discharge).
double episode_value(const SepsisMdp& mdp, const PolicyTable& policy, double gamma,
                     int horizon = kHorizon);
// The same per start state: V_horizon(s) for every one of the 1442 states.
std::vector<double> finite_horizon_values(const SepsisMdp& mdp, const PolicyTable& policy,
                                          double gamma, int horizon = kHorizon);
// Σ_s initial(s) · values(s).
double expected_start_value(const SepsisMdp& mdp, std::span<const double> values);

struct PolicyIterationSettings {
  double gamma = 0.99;       // the paper's
  int max_iterations = 100;  // Howard's iteration converges in a handful here
  // An action replaces the current one only if it improves Q by more than this (ties keep the
  // current action, and the first policy is action 0 everywhere: the policy is deterministic).
  double improvement_tolerance = 1e-12;
};

struct PolicyIterationResult {
  std::vector<int> policy;    // one action per full state (kNumFullStates)
  std::vector<double> value;  // V* over the 1442 states
  int iterations = 0;         // improvement steps until the policy was stable
};

// Optimal policy of the full-information (diabetes seen) absorbing MDP. Error if it has not
// converged after max_iterations.
PolicyIterationResult policy_iteration(const SepsisMdp& mdp,
                                       const PolicyIterationSettings& settings = {});

struct ValueIterationSettings {
  double gamma = 0.99;
  double tolerance = 1e-10;  // stop when no value moves by more than this in a sweep
  int max_iterations = 100000;
};

struct ValueIterationResult {
  std::vector<int> policy;    // greedy action per full state (ties to the lowest index)
  std::vector<double> value;  // over the 1442 states, under the given reward
  int iterations = 0;
};

// Optimal policy in the true dynamics for the reward r(obs, a) (reward: kNumObsStates ×
// kNumActions, rows by obs_index), paid on every step from a non-absorbing state, as the transfer
// wrapper pays wᵀφ(s, a) of the observation before the step; death and discharge pay 0. The
// learned reward is all the solver sees; the true reward only judges the policy afterwards
// (episode_value). Its policy sees the full state, like the optimal one. Error if γ is not in
// [0, 1) or it has not converged.
ValueIterationResult value_iteration(const SepsisMdp& mdp, const RowMatrixD& reward,
                                     const ValueIterationSettings& settings = {});

}  // namespace batchirl::sepsis
