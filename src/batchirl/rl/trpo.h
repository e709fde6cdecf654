// Trust Region Policy Optimization (Schulman et al. 2015) in the form GAIL's and GMMIL's code ran
// it (Ho & Ermon's policyopt, which GMMIL forked; thesis ch. 5): one natural-gradient step per
// batch of whole episodes, the step solved by conjugate gradient on Fisher-vector products and
// scaled to the KL trust region, then a backtracking line search that accepts a fraction of it
// only if the mean KL stays ≤ max_kl and the surrogate improves by at least 10% of the linear
// prediction; advantages by GAE on a learned value function; observations standardised by
// running statistics. The reward can be replaced by a hook (GMMIL's MMD witness, GAIL's
// discriminator); the true episode returns are reported either way.
//
// Documented choices where the authors' code is not followed exactly:
//  - Value function: regression on the λ-returns by Adam (vf_epochs passes of minibatches per
//    iteration) on standardised targets, instead of Ho's trust-region (Gauss-Newton, KL 0.01)
//    step. Adam reuses nn/adam.h, needs no second solver, and its many small steps fit the
//    value well within one batch; the targets are standardised per batch (with the output layer
//    rescaled so that predictions are preserved, as PopArt) because returns of O(100) would
//    otherwise take Adam thousands of steps just to move the output bias.
//  - The time limit, two consistent ways (Pardo et al. 2018, "Time limits in RL"). Default: the
//    limit is outside the MDP, so an episode truncated by it is bootstrapped with V(s_T) and V
//    sees the observation only, like the policy. Or (bootstrap_truncated = false,
//    vf_time_feature = true) it is part of the MDP: truncation is terminal and V also sees
//    t / max_episode_steps, as the value function of Ho's code did. Terminated episodes are
//    never bootstrapped, and an episode cut at batch_steps (env without a time limit) always is.
//  - The observation normaliser is updated after the policy step with the batch just used, so
//    the step's trust region is measured against exactly the policy that sampled the batch.
//  - A Gaussian policy's draws are recorded as drawn (for log π) and clipped to the env's Box
//    only for stepping, as Stable-Baselines3 does.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/core/types.h"
#include "batchirl/env/env.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/policy.h"
#include "batchirl/rl/trpo_policy.h"

namespace batchirl::rl {

class DqnCheckpointWriter;  // rl/dqn_checkpoint.h: typed datasets of one checkpoint file
class DqnCheckpointReader;

struct TrpoSettings {
  // --- policy: MLP with tanh hidden layers (GMMIL's imitate_mj.py: 2×100) ---
  std::vector<int> hidden{100, 100};
  double log_std_init = 0.0;  // Gaussian policies: σ = 1 at the start
  // --- trust-region step (Schulman's / Ho's values) ---
  double max_kl = 0.01;
  int cg_iters = 10;
  double cg_damping = 0.1;  // F + damping·I, which keeps CG well-posed where F is singular
  int line_search_backtracks = 10;
  double line_search_accept_ratio = 0.1;
  // --- advantages ---
  double gamma = 0.995;
  double lam = 0.97;
  bool standardize_advantages = true;
  // --- sampling ---
  // Whole episodes are collected until at least batch_steps steps (Ho's min_total_sa). 5000 is
  // the classic-control GAIL pipeline's value; GMMIL's MuJoCo train.sh used 50000. An env with
  // no time limit has its episode cut at batch_steps (bootstrapped, not counted in returns).
  int64_t batch_steps = 5000;
  int iterations = 100;
  bool normalize_observations = true;
  // Stop early once an iteration's mean true episode return reaches this (NaN = never).
  double target_return = std::numeric_limits<double>::quiet_NaN();
  // --- value function (see the header comment) ---
  std::vector<int> vf_hidden{100, 100};
  double vf_lr = 1e-3;
  int vf_epochs = 5;
  int vf_batch_size = 64;
  bool bootstrap_truncated = true;  // see the header comment on the time limit
  bool vf_time_feature = false;
  // Policy init from seed, value init from seed + 1, its minibatch order from seed + 2, action
  // draws from a stream apart from the episodes' reset seeds (seed·2³² + episode index).
  uint64_t seed = 0;
};
BATCHIRL_SETTINGS(TrpoSettings, hidden, log_std_init, max_kl, cg_iters, cg_damping,
                  line_search_backtracks, line_search_accept_ratio, gamma, lam,
                  standardize_advantages, batch_steps, iterations, normalize_observations,
                  target_return, vf_hidden, vf_lr, vf_epochs, vf_batch_size, bootstrap_truncated,
                  vf_time_feature, seed)

// Error naming the field if a value is out of range.
void validate(const TrpoSettings& s);

// What an iteration did, for progress lines and tests.
struct TrpoIterationStats {
  int iteration = 0;        // 0-based
  int64_t steps = 0;        // in this batch
  int64_t total_steps = 0;  // since the start
  int episodes = 0;         // whole episodes in this batch
  double mean_return = 0;   // of the env's own reward, over whole episodes
  double mean_length = 0;
  double mean_reward = 0;     // per step, of the reward optimised (the hook's if given)
  double kl = 0;              // mean KL(old ‖ new) of the accepted step (0 if none)
  double surrogate_gain = 0;  // improvement of the surrogate by the accepted step
  double entropy = 0;         // mean entropy of the sampling policy
  bool step_accepted = false;
  double step_fraction = 0;          // of the full natural step, 2^-k
  double vf_explained_variance = 0;  // of the λ-returns by V before its fit
  double seconds = 0;                // wall time of the iteration
};

// rewards has one entry per row of obs (the env's rewards on entry, to be overwritten); obs are
// the raw observations s_t and acts the actions taken in them (Gaussian draws before clipping).
using TrpoRewardFn = std::function<void(const RowMatrixF& obs, const ActionBatch& acts,
                                        std::vector<double>& rewards)>;
using TrpoCallback = std::function<void(const TrpoIterationStats&)>;

// Running mean and variance of observations (Chan et al.'s parallel form of Welford's update, one
// batch at a time), in double.
class RunningMeanStd {
 public:
  explicit RunningMeanStd(int dim = 0);
  void update(const RowMatrixD& x);
  int64_t count() const { return count_; }
  const Eigen::VectorXd& mean() const { return mean_; }
  Eigen::VectorXd variance() const;  // population variance (0 before any data)
  // (x − mean) / sqrt(var + 1e-8): the epsilon keeps a constant dimension finite.
  nn::Normalizer normalizer() const;
  const Eigen::VectorXd& m2() const { return m2_; }
  // From a checkpoint; Error on a width mismatch or a negative count.
  void restore(int64_t count, const Eigen::VectorXd& mean, const Eigen::VectorXd& m2);

 private:
  int64_t count_ = 0;
  Eigen::VectorXd mean_, m2_;
};

// V(s[, t]) by an MLP fitted to λ-returns with Adam, on targets standardised per fit.
class TrpoValueFunction {
 public:
  TrpoValueFunction(int input_dim, const TrpoSettings& settings);
  Eigen::VectorXd predict(const RowMatrixD& x) const;
  // Returns the mean squared error (in standardised units) of the last epoch.
  double fit(const RowMatrixD& x, const Eigen::VectorXd& targets);
  // Parameters, Adam moments, minibatch generator and target scaling under names prefix_*.
  void write_state(DqnCheckpointWriter& w, const std::string& prefix) const;
  void read_state(DqnCheckpointReader& r, const std::string& prefix);

 private:
  nn::Network<double> net_;
  nn::Adam<double> adam_;
  Pcg64 rng_;
  int epochs_, batch_size_;
  double mu_ = 0.0, sigma_ = 1.0;  // V = mu + sigma · net(x)
};

class TrpoTrainer {
 public:
  // The policy is categorical for a Discrete env, Gaussian for a Box one. Error if settings are
  // invalid or the env has fewer than 2 discrete actions.
  TrpoTrainer(const EnvSpec& env, const TrpoSettings& settings);

  // One iteration: sample a batch in env (which must have the spec given at construction),
  // relabel its rewards with reward if given, one TRPO step, one value fit, normaliser update.
  TrpoIterationStats iterate(Env& env, const TrpoRewardFn& reward = {});
  // settings.iterations iterations (or until target_return), calling callback after each.
  std::vector<TrpoIterationStats> train(Env& env, const TrpoRewardFn& reward = {},
                                        const TrpoCallback& callback = {});

  // The current policy (a float snapshot with the current normaliser) for rollouts and eval.
  std::shared_ptr<Policy> policy() const { return model_.policy(normalizer_); }
  const TrpoPolicyModel& model() const { return model_; }
  const std::optional<nn::Normalizer>& normalizer() const { return normalizer_; }
  const TrpoSettings& settings() const { return settings_; }
  // Everything iterate() carries from one iteration to the next (policy and value parameters,
  // Adam, observation statistics, the action and minibatch generators, the counters), so that a
  // trainer built with the same spec and settings and given read_state continues bit-identically.
  void write_state(DqnCheckpointWriter& w) const;
  // Error naming the checkpoint if a width differs from this trainer's.
  void read_state(DqnCheckpointReader& r);
  int iterations_done() const { return iteration_; }
  int64_t total_steps() const { return total_steps_; }

 private:
  EnvSpec spec_;
  TrpoSettings settings_;
  TrpoPolicyModel model_;
  TrpoValueFunction vf_;
  RunningMeanStd obs_stats_;
  std::optional<nn::Normalizer> normalizer_;
  Pcg64 action_rng_;
  uint64_t episodes_started_ = 0;
  int iteration_ = 0;
  int64_t total_steps_ = 0;
};

}  // namespace batchirl::rl
