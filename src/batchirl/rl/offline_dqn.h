// Offline (batch) Double DQN: a QLearner over a fixed train split with rewards from the caller,
// stopped by the TD loss on a validation split (thesis Table 4.5.3). No environment anywhere in
// this API; it is the batch IRL loop's MDP solver. With bcq_threshold > 0 the targets and the
// greedy policy keep to the actions a behaviour model supports (q_policy.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "batchirl/data/dataset.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/rl/dqn_settings.h"
#include "batchirl/rl/policy.h"
#include "batchirl/rl/q_learning.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl::rl {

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

class OfflineDqn {
 public:
  // train: transitions to learn from; validation: for the stopping rule (may be empty: then it
  // runs max_iterations). Both must be discrete with the same obs_dim and num_actions.
  // behavior is required when settings.bcq_threshold > 0 (and ignored otherwise).
  OfflineDqn(const Dataset& train, const Dataset& validation, const RewardFn& reward,
             const OfflineDqnSettings& settings, std::shared_ptr<const Policy> behavior = nullptr);
  static std::unique_ptr<OfflineDqn> resume(const Dataset& train, const Dataset& validation,
                                            const RewardFn& reward,
                                            const OfflineDqnSettings& settings,
                                            const std::filesystem::path& checkpoint,
                                            std::shared_ptr<const Policy> behavior = nullptr);
  // Runs to max_iterations or convergence (or until_iteration for tests; -1 = no limit).
  OfflineResult run(int64_t until_iteration = -1);
  void save_checkpoint(const std::filesystem::path& path) const;
  // Mean (unweighted) Huber TD loss over the validation subsample, current networks.
  double validation_loss() const { return learner_->td_loss(val_); }

  int64_t iterations() const { return iter_; }
  const nn::Network<float>& online_network() const { return learner_->online(); }
  const nn::Network<float>& target_network() const { return learner_->target(); }

 private:
  OfflineDqnSettings s_;
  std::optional<nn::Normalizer> norm_;
  std::shared_ptr<const Policy> behavior_;
  Transitions train_, val_;  // normalised if offline_normalize; next_penalty when constrained
  std::unique_ptr<QLearner> learner_;  // built after the checks of the data
  int64_t iter_ = 0;
  bool converged_ = false;
  double last_val_loss_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<int64_t, double>> val_history_;
  uint64_t data_fingerprint_ = 0;
};

// Convenience: one offline solve to completion.
// With settings.bcq_threshold > 0, result.acting is a SupportConstrainedPolicy over behavior.
OfflineResult train_offline(const Dataset& train, const Dataset& validation, const RewardFn& reward,
                            const OfflineDqnSettings& settings,
                            std::shared_ptr<const Policy> behavior = nullptr);

}  // namespace batchirl::rl
