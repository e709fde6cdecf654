// Behaviour cloning for Box (continuous) actions: the thesis's BC baseline of chapter 5, "a map
// S → A with the mean squared error loss for continuous actions" (§5.4), used on Reacher.
//
// The network is discrete BC's (TrilSettings: the tanh trunk `hidden` + the `feature_dim` layer,
// normc(1.0), then a linear head of act_dim units, normc(head_gain)) with the squared error in
// place of the cross-entropy: L = mean over batch and dimensions of (μ(s) − a)², on raw actions
// (no target scaling, as the thesis). Optimisation, the train/validation split and early stopping
// are discrete BC's too (Adam, batch_size, eval_every, patience, min_improvement on the full
// validation MSE, best weights kept; il/tril.h), so `bc` means one recipe on both action kinds.
// The observation normaliser is fitted on the train split (z-score, clip ±normalizer_clip).
//
// The model is a rl::GaussianPolicy (part "mean", vector "log_std"): greedy acting plays μ(s),
// which is how batchirl evaluates it. The squared error does not train σ; it is set after
// training to its maximum-likelihood value given μ, the per-dimension RMS residual on the train
// split (floored at 1e-6), so a sampling rollout draws from the Gaussian that fits the data.
// Deliberate choice against OpenAI Baselines' behavior_clone.py (which the thesis's GMMIL code
// is based on): it regresses a *sampled* action (stochastic=True), adding σ-noise to the
// prediction; here the mean is regressed, which is the estimator the thesis describes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <vector>

#include "batchirl/data/split.h"
#include "batchirl/il/tril.h"
#include "batchirl/nn/architecture.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/gaussian_policy.h"

namespace batchirl::il {

struct ContinuousBcHistory {
  std::vector<int64_t> iterations;  // iteration of each evaluation (0 = before training)
  std::vector<double> train_loss;   // mean minibatch MSE since the previous evaluation (NaN at 0)
  std::vector<double> val_mse;      // full validation MSE
  int64_t iterations_run = 0;
  int64_t best_iteration = 0;  // whose weights the model holds
  double best_val_mse = std::numeric_limits<double>::infinity();
  bool stopped_early = false;      // by patience or stop_below, before max_iterations
  bool overlapping_split = false;  // one episode: validation = train
  int train_transitions = 0, validation_transitions = 0;
};

struct ContinuousBcModel {
  TrilSettings settings;       // as run (lambda and transition_loss are not used)
  nn::Network<float> network;  // part "mean", vector "log_std" (rl::GaussianPolicy's layout)
  nn::Normalizer normalizer;   // the network sees normalizer.apply(raw observation)
  int obs_dim = 0, act_dim = 0;
  ContinuousBcHistory history;

  // The acting policy (greedy: μ(s)).
  std::shared_ptr<rl::GaussianPolicy> policy() const;
};

// The network's shape (see the file comment); Error for non-positive dimensions.
nn::Architecture continuous_bc_architecture(const TrilSettings& settings, int obs_dim, int act_dim);

// Trains on split.train, early-stops on split.validation. Error for bad settings, a discrete or
// empty dataset, non-finite values or train/validation splits that do not match.
ContinuousBcModel train_continuous_bc(const Split& split, const TrilSettings& settings = {});

// Writes an ordinary model file (atomically) with metadata {"kind": "gaussian", "trained_by":
// "bc", "settings", "history"}: methods/method.h's load_policy_file reads it as a GaussianPolicy.
void save_continuous_bc(const std::filesystem::path& path, const ContinuousBcModel& model);
// Reads such a file back whole (settings and history too, for a resumed run's result). Error
// naming the file if it is not one, or its network does not fit its recorded settings.
ContinuousBcModel load_continuous_bc(const std::filesystem::path& path);

}  // namespace batchirl::il
