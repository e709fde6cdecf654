// Double DQN (van Hasselt et al. 2016) with proportional prioritised replay, Huber TD loss,
// global-norm gradient clipping and Polyak target averaging: the MDP solver of thesis §4.5 with the
// hyper-parameters of Table 4.5.3. Two drivers share one learner: online (steps an Env; trains the
// experts) and offline (a fixed Dataset and a reward callback; the batch IRL loop's solver).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/core/types.h"
#include "batchirl/data/dataset.h"
#include "batchirl/env/env.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/policy.h"
#include "batchirl/rl/replay.h"

namespace batchirl::rl {

struct DqnSettings {
  // --- network and optimiser (thesis Table 4.5.3) ---
  std::vector<int> hidden{128, 128};  // 2 hidden layers of 128, tanh; exactly |A| linear Q outputs
  double lr = 3e-4;                   // Adam
  double adam_eps = 1e-4;
  int batch_size = 64;
  double gamma = 0.99;
  double huber_delta = 1.0;
  // Not in the thesis table; the authors' code (baselines deepq) clipped the gradient norm at 10.
  double grad_clip_norm = 10.0;
  double tau = 0.01;  // Polyak: target ← τ·online + (1 − τ)·target after every gradient step
  // --- replay ---
  bool prioritized = true;  // PER (thesis: Y)
  double per_alpha = 0.6;
  double per_beta0 = 0.9;  // annealed linearly to 1 over the run (max_steps or max_iterations)
  double per_eps = 1e-6;
  int64_t buffer_capacity = 50000;  // online ring buffer; offline uses the whole train split
  // --- online driver (expert training; the thesis gives no values, these are documented choices)
  int64_t max_steps = 100000;      // environment steps
  int64_t learning_starts = 1000;  // env steps of ε-greedy play before the first update
  int train_every = 1;             // an update round every train_every env steps ...
  int gradient_steps = 1;          // ... of this many gradient steps
  // ε-greedy: linear from eps_start to eps_end over eps_fraction · max_steps, then constant.
  double eps_start = 1.0;
  double eps_end = 0.02;
  double eps_fraction = 0.1;
  // The network sees (s − centre) / half-width of the env's observation Box where it is finite
  // (MountainCar's velocity spans ±0.07), unchanged elsewhere; stored with the model.
  bool normalize_observations = true;
  int64_t eval_every = 5000;   // greedy evaluation of eval_episodes episodes every eval_every steps
  int eval_episodes = 20;      // if its mean reaches target_return, confirm on 100 episodes
  int confirm_episodes = 100;  // and stop when the 100-episode mean reaches target_return too
  double target_return = std::numeric_limits<double>::quiet_NaN();  // NaN = env's threshold
  // --- offline driver (thesis Table 4.5.3) ---
  int64_t max_iterations = 30000;       // gradient steps
  double val_loss_target = 1e-2;        // stop once the validation TD loss falls below this
  int64_t val_check_every = 500;        // check interval (the thesis gives none)
  int64_t val_max_transitions = 10000;  // validation subsample (fixed, seeded) to bound its cost
  bool offline_normalize = false;  // thesis: no state normaliser for DQN; true fits one on train
  // Offline only. 0 = plain Double DQN (the thesis). > 0 = a support constraint in the manner of
  // discrete BCQ (Fujimoto et al. 2019): the argmax of the Double-DQN target and of the greedy
  // policy ranges only over actions a with π_b(a|s) ≥ threshold · max_a' π_b(a'|s), for a behaviour
  // model π_b passed to the solver (in the IRL loop: TRIL's π0). Demonstrations hold the expert's
  // actions only, so without it the target bootstraps from Q-values of actions the data never
  // shows (extrapolation error) — measured here: CartPole-v0 policies of return 9–80 against 200.
  double bcq_threshold = 0.0;
  // --- run control ---
  uint64_t seed = 0;
  int64_t checkpoint_every = 0;           // 0 = never; else every K env steps (online) / iterations
  std::filesystem::path checkpoint_path;  // where checkpoints go (required if checkpoint_every > 0)
  bool quiet = false;                     // no progress line

  // Throws Error naming the field if a value is out of range (the drivers also require a
  // checkpoint_path when checkpoint_every > 0).
  void validate() const;
};

// Settings as JSON/TOML-friendly key/value pairs (checkpoint_path and quiet are not included).
nlohmann::json to_json(const DqnSettings& s);
// Unknown keys or wrong types → Error naming `where` and the key. Missing keys keep `base`.
DqnSettings dqn_settings_from_json(const nlohmann::json& j, const DqnSettings& base = {},
                                   std::string_view where = "dqn settings");
// TOML file (flat table, same keys as to_json) → settings; Error naming file and key.
DqnSettings load_dqn_settings_toml(const std::filesystem::path& path, const DqnSettings& base = {});
std::string dqn_settings_to_toml(const DqnSettings& s);

// The Q-network architecture: one part "q", hidden tanh layers, num_actions linear outputs.
nn::Architecture q_architecture(int obs_dim, int num_actions, const std::vector<int>& hidden);

// y_b = r_b + γ·(1 − terminated_b)·q_target_next(b, argmax_a q_online_next(b, a)). Bootstrapping
// stops only on termination: a truncated (time-limit) transition still bootstraps.
void double_dqn_targets(const RowMatrixF& q_online_next, const RowMatrixF& q_target_next,
                        std::span<const float> rewards, std::span<const uint8_t> terminated,
                        double gamma, Eigen::VectorXf& targets);

// Greedy policy over a Q-network: one-hot probabilities of argmax Q (ties to the lowest action),
// action_scores = Q-values. Owns the network and its optional input normaliser.
class QPolicy : public Policy {
 public:
  QPolicy(nn::Network<float> network, std::optional<nn::Normalizer> normalizer);
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  void action_scores(const RowMatrixF& obs, RowMatrixF& scores) const override;
  std::string name() const override { return "dqn"; }
  // Q(s, ·) for raw observations.
  void q_values(const RowMatrixF& obs, RowMatrixF& q) const;
  const nn::Network<float>& network() const { return network_; }
  const std::optional<nn::Normalizer>& normalizer() const { return normalizer_; }

  // nn/model_io layout; metadata is stored verbatim (e.g. a JSON summary).
  void save(const std::filesystem::path& path, const std::string& metadata = "") const;
  // Error (naming the file) unless the file holds a Q-network: one part "q" on the network input.
  static std::shared_ptr<QPolicy> load(const std::filesystem::path& path);

 private:
  nn::Network<float> network_;
  std::optional<nn::Normalizer> normalizer_;
  int obs_dim_, num_actions_;
};

// The normaliser from an observation Box: centre and half-width where both bounds are finite,
// mean 0 / std 1 elsewhere.
nn::Normalizer box_normalizer(const EnvSpec& spec);

// Minibatch buffers of one update, reused between steps (defined in the .cc).
struct UpdateWorkspace;

struct EvalPoint {
  int64_t step = 0;
  int episodes = 0;
  double mean = 0.0, std = 0.0;
};

// ---------------------------------------------------------------------------------------------
// Online Double DQN on a simulator. Training episode e starts from reset(seed + 1e6 + e);
// evaluation episode k from reset(seed + 2e6 + k) (the same start states at every evaluation).
class OnlineDqn {
 public:
  OnlineDqn(Env& env, const DqnSettings& settings);
  ~OnlineDqn();
  // Restores a checkpoint written by save_checkpoint for the same env and settings (Error if the
  // file is unreadable or does not match).
  static std::unique_ptr<OnlineDqn> resume(Env& env, const DqnSettings& settings,
                                           const std::filesystem::path& checkpoint);

  // Runs until max_steps env steps, or until the confirmed evaluation reaches the target, or
  // until `until_step` (for tests; -1 = no limit). Returns true if the target was reached.
  bool run(int64_t until_step = -1);
  // Weights, target weights, Adam state, replay (transitions, priorities), RNG states, the env's
  // state mid-episode, counters and the best model so far; written atomically (HDF5).
  void save_checkpoint(const std::filesystem::path& path) const;

  int64_t steps() const { return steps_; }
  int64_t episodes() const { return episodes_; }
  int64_t gradient_steps() const { return grad_steps_; }
  bool solved() const { return solved_; }
  double wall_seconds() const { return wall_seconds_; }
  const std::vector<EvalPoint>& evaluations() const { return evals_; }
  const nn::Network<float>& online_network() const { return online_; }
  const nn::Network<float>& target_network() const { return target_; }
  // The greedy policy of the current weights, and of the best evaluated weights (the current
  // ones if there was no evaluation yet). Best = highest confirmed (100-episode) mean, else the
  // highest short-evaluation mean.
  std::shared_ptr<QPolicy> current_policy() const;
  std::shared_ptr<QPolicy> best_policy() const;
  double target_return() const { return target_return_; }

 private:
  void step_once();
  void train_round();
  double epsilon() const;
  void evaluate();

  Env& env_;
  DqnSettings s_;
  double target_return_;
  int obs_dim_, num_actions_;
  std::optional<nn::Normalizer> norm_;
  nn::Network<float> online_, target_;
  nn::Adam<float> adam_;
  std::unique_ptr<Replay> replay_;
  std::unique_ptr<UpdateWorkspace> ws_;
  Pcg64 rng_;  // ε-greedy draws
  // Ring of transitions, indexed by replay slot; observations already normalised.
  RowMatrixF obs_, next_obs_;
  std::vector<int> actions_;
  std::vector<float> rewards_;
  std::vector<uint8_t> terminated_;
  int64_t steps_ = 0, episodes_ = 0, grad_steps_ = 0;
  double episode_return_ = 0.0;
  bool in_episode_ = false;
  std::vector<double> recent_returns_;  // last 100 training episode returns
  std::vector<EvalPoint> evals_;
  Eigen::VectorXf best_params_;
  double best_score_ = -std::numeric_limits<double>::infinity();
  bool best_confirmed_ = false;
  bool solved_ = false;
  double wall_seconds_ = 0.0;
};

// ---------------------------------------------------------------------------------------------
// Offline (batch) Double DQN: no environment anywhere in this API. Rewards come from the caller.

// out[i] = r(dataset transition idx[i]); called once per split at the start of a solve (the reward
// is fixed for one solve, so it is precomputed rather than recomputed per minibatch).
using RewardFn =
    std::function<void(const Dataset&, std::span<const int64_t> idx, std::span<double> out)>;
// The dataset's own stored rewards.
RewardFn dataset_rewards();

struct OfflineResult {
  std::shared_ptr<QPolicy> policy;       // the trained Q-network (what a model file stores)
  std::shared_ptr<const Policy> acting;  // the policy to act with: policy, or policy restricted
                                         // to the behaviour model's support (bcq_threshold > 0)
  int64_t iterations = 0;
  bool converged = false;  // the validation TD loss fell below val_loss_target
  double final_val_loss = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<int64_t, double>> val_history;  // (iteration, validation TD loss)
};

// A greedy Q-policy restricted to the actions a behaviour model supports (bcq_threshold above).
// action_scores are the Q-values with unsupported actions at -1e9, so top-k ranks the supported
// ones first.
class SupportConstrainedPolicy : public Policy {
 public:
  SupportConstrainedPolicy(std::shared_ptr<const QPolicy> q, std::shared_ptr<const Policy> behavior,
                           double threshold);
  int num_actions() const override { return q_->num_actions(); }
  int obs_dim() const override { return q_->obs_dim(); }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  void action_scores(const RowMatrixF& obs, RowMatrixF& scores) const override;
  std::string name() const override { return "dqn+support"; }
  const std::shared_ptr<const QPolicy>& q_policy() const { return q_; }
  const std::shared_ptr<const Policy>& behavior() const { return behavior_; }
  double threshold() const { return threshold_; }

 private:
  std::shared_ptr<const QPolicy> q_;
  std::shared_ptr<const Policy> behavior_;
  double threshold_;
};

// penalty (n x |A|) = 0 where π_b(a|s) ≥ threshold · max_a' π_b(a'|s), else -1e9.
void support_penalty(const Policy& behavior, const RowMatrixF& obs, double threshold,
                     RowMatrixF& penalty);

class OfflineDqn {
 public:
  // train: transitions to learn from; validation: for the stopping rule (may be empty: then it
  // runs max_iterations). Both must be discrete with the same obs_dim and num_actions.
  // behavior is required when settings.bcq_threshold > 0 (and ignored otherwise).
  OfflineDqn(const Dataset& train, const Dataset& validation, const RewardFn& reward,
             const DqnSettings& settings, std::shared_ptr<const Policy> behavior = nullptr);
  ~OfflineDqn();
  static std::unique_ptr<OfflineDqn> resume(const Dataset& train, const Dataset& validation,
                                            const RewardFn& reward, const DqnSettings& settings,
                                            const std::filesystem::path& checkpoint,
                                            std::shared_ptr<const Policy> behavior = nullptr);
  // Runs to max_iterations or convergence (or until_iteration for tests; -1 = no limit).
  OfflineResult run(int64_t until_iteration = -1);
  void save_checkpoint(const std::filesystem::path& path) const;
  // Mean (unweighted) Huber TD loss over the validation subsample, current networks.
  double validation_loss();

  int64_t iterations() const { return iter_; }
  const nn::Network<float>& online_network() const { return online_; }
  const nn::Network<float>& target_network() const { return target_; }

 private:
  void gradient_step();

  DqnSettings s_;
  std::optional<nn::Normalizer> norm_;
  RowMatrixF obs_, next_obs_;  // train split, normalised if offline_normalize
  std::vector<int> actions_;
  std::vector<float> rewards_;
  std::vector<uint8_t> terminated_;
  std::shared_ptr<const Policy> behavior_;
  RowMatrixF next_penalty_, val_next_penalty_;  // support constraint at s' (empty when off)
  RowMatrixF val_obs_, val_next_obs_;
  std::vector<int> val_actions_;
  std::vector<float> val_rewards_;
  std::vector<uint8_t> val_terminated_;
  nn::Network<float> online_, target_;
  nn::Adam<float> adam_;
  std::unique_ptr<Replay> replay_;
  std::unique_ptr<UpdateWorkspace> ws_;
  int64_t iter_ = 0;
  bool converged_ = false;
  double last_val_loss_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<int64_t, double>> val_history_;
  uint64_t data_fingerprint_ = 0;
};

// Convenience: one offline solve to completion.
// With settings.bcq_threshold > 0, result.acting is a SupportConstrainedPolicy over behavior.
OfflineResult train_offline(const Dataset& train, const Dataset& validation, const RewardFn& reward,
                            const DqnSettings& settings,
                            std::shared_ptr<const Policy> behavior = nullptr);

}  // namespace batchirl::rl
