// Deep Successor Feature Network (thesis §4.3, eqs. 4.1-4.2, Algorithm 4, Table 4.5.3): a batch,
// off-policy TD estimator of the feature expectations μ^π(s,a) = E_π[Σ_t γ^t φ(s_t,a_t) | s,a]
// of a fixed policy π, and of μ^π = E_{s0}[Σ_a π(a|s0) μ^π(s0,a)], from transitions alone.
//
// Deliberate choices (against the authors' code, notes §1.5): a real 2×64 tanh MLP on the
// normalised state with one d-vector per action; a Polyak target network; the full expectation
// over π(·|s′); bootstrapping stops only at true termination (truncation bootstraps); μ^π is read
// out over every episode's first observation. The loss, its value and δ are in the units of μ
// (optionally the network learns (1−γ)·μ; see DsfnSettings).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/core/types.h"
#include "batchirl/data/dataset.h"
#include "batchirl/irl/mu_model.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl::irl {

struct DsfnSettings {
  std::vector<int> hidden = {64, 64};  // Table 4.5.3: 2 hidden layers of 64, tanh
  double head_gain = 0.01;             // normc gain of the linear output layer (starts near 0)
  nn::AdamSettings adam{};             // lr 3e-4, eps 1e-4 (Table 4.5.3)
  int batch_size = 32;                 // uniform draws with replacement from the train split
  double gamma = 0.99;
  double tau = 0.01;  // Polyak rate of the target network θ′ ← τθ + (1−τ)θ′, every iteration
  int64_t max_iterations = 50000;
  // Stop as soon as the validation TD loss (below) is < delta. It is checked every eval_every
  // iterations (and after the last one): each check costs two forwards over the whole
  // validation split, so 500 keeps it a few percent of the training time at thesis sizes.
  double delta = 5e-3;
  int eval_every = 500;
  // false (default): the network's head is μ itself (as the thesis). true: the head is (1−γ)·μ,
  // regressed on (1−γ)φ + γ·Σ π·head(s′), and μ = head/(1−γ) on readout: same fixed point with
  // O(1) outputs. Measured on CartPole-v0 (10 episodes, 50 000 iterations, 3 seeds) the scaled
  // head was no faster and a little worse (|μ̂ − μ_MC|/|μ_MC| 1.3-2.0% against 1.0-1.4%): the
  // error is dominated by the target network's lag, ≈ γ^(τ·iterations) (0.61, 0.37, 0.14, 0.015
  // after 5k, 10k, 20k, 50k iterations in both forms), not by Adam's step size.
  // Either way the loss (what is trained, reported and compared with delta) is the thesis's
  // L = mean_b Σ_k (μθ(s_b,a_b)_k − y_b,k)² in units of μ, with
  // y = φ(s,a) + γ·(1−terminated)·Σ_a′ π(a′|s′)·μθ′(s′,a′). At thesis sizes it stays far above
  // 5e-3 (0.03-0.07 for d = 6, 0.6-4 for d = 66 after 50 000 iterations), so max_iterations is
  // what ends a fit there.
  bool scale_by_one_minus_gamma = false;
  double grad_clip = 0.0;  // global-norm clipping of each gradient; 0 = none (thesis: none)
  uint64_t seed = 0;       // network initialisation and batch draws
  bool quiet = true;       // false: progress line on stderr (set by the run, not recorded)
};
// gamma in [0, 1), positive batch_size, eval_every, lr and hidden widths (<=
// limits::kMaxLayerWidth), tau in (0, 1]; read with the settings (core/settings.h) and again before
// a fit.
void validate(const DsfnSettings& s);
BATCHIRL_SETTINGS(DsfnSettings, hidden, head_gain, adam, batch_size, gamma, tau, max_iterations,
                  delta, eval_every, scale_by_one_minus_gamma, grad_clip, seed)

struct DsfnCheck {
  int64_t iteration = 0;
  double train_loss = 0.0;  // mean batch loss since the previous check
  double val_loss = 0.0;    // validation TD loss of the online network θ
};

struct DsfnFitInfo {
  int64_t iterations = 0;  // iterations run (the weights kept are θ after the last one)
  bool converged = false;  // the last check had val_loss < delta
  double val_loss = 0.0;   // at the last check
  double seconds = 0.0;    // wall time of fit, including the precomputation
  std::vector<DsfnCheck> checks;
};

// A fitted estimator μθ(s,·) for one policy π (inference only; const and thread-safe).
class DsfnModel : public MuModel {
 public:
  DsfnModel() = default;
  // network: input obs_dim, one part of output num_actions·dim (the d-vector of action a in
  // columns [a·dim, (a+1)·dim)); normalizer applied to raw observations first; output_scale k:
  // μ = k·head (k = 1/(1−γ) when trained with scale_by_one_minus_gamma, else 1).
  DsfnModel(nn::Network<float> network, nn::Normalizer normalizer, int num_actions, int dim,
            double gamma, double output_scale);

  int obs_dim() const override { return network_.architecture().input_dim; }
  int num_actions() const override { return num_actions_; }
  int dim() const override { return dim_; }
  double gamma() const override { return gamma_; }
  double output_scale() const { return output_scale_; }
  const nn::Network<float>& network() const { return network_; }
  const nn::Normalizer& normalizer() const { return normalizer_; }
  const DsfnFitInfo& info() const { return info_; }
  void set_info(DsfnFitInfo info) { info_ = std::move(info); }

  // n × (num_actions·dim): μθ(s_i, a) for every action a, blocks as in the network's output.
  // mu, mu_state and mu_of_policy come from MuModel.
  RowMatrixD mu_all(const RowMatrixF& obs) const override;
  // The TD loss of this model on a dataset, targets from the model itself (θ′ = θ): the
  // mean over transitions of ‖μθ(s,a) − φ(s,a) − γ(1−terminated)Σ_a′ π(a′|s′)μθ(s′,a′)‖².
  double td_loss(const Dataset& data, const FeatureMap& phi, const Policy& pi) const;

 private:
  nn::Network<float> network_;
  nn::Normalizer normalizer_;
  int num_actions_ = 0, dim_ = 0;
  double gamma_ = 0.0, output_scale_ = 1.0;
  DsfnFitInfo info_;
};

// The TD targets of a batch in the network's head units (eq. 4.1, scaled by c):
// y_b = phi_scale·φ_b + γ·(1 − terminated_b)·Σ_a′ next_probs(b,a′)·next_head(b, a′·d..a′·d+d).
// phi (B×d), next_probs (B×A), next_head (B×A·d). phi_scale = 1−γ for the scaled head, else 1.
void dsfn_td_targets(const RowMatrixF& phi, const RowMatrixF& next_probs,
                     const RowMatrixF& next_head, std::span<const uint8_t> terminated, double gamma,
                     double phi_scale, RowMatrixF& targets);

class Dsfn {
 public:
  // Fits μθ for policy pi on train, stopping by the validation TD loss on val (Algorithm 4).
  // φ(s,a) and π(·|s′) are computed once for every transition. Throws Error naming the field for
  // empty train or val data, continuous actions, dimension mismatches between data, phi and pi,
  // non-finite φ or π, or settings out of range (gamma ∉ [0,1), batch_size, tau, ...).
  static DsfnModel fit(const Dataset& train, const Dataset& val, const FeatureMap& phi,
                       const Policy& pi, const DsfnSettings& settings = {});
};

// DSFN behind the μ-model interface: one fit per call, read out over the first observations of
// every train and validation episode (MuEstimator).
class DsfnEstimator : public MuEstimator {
 public:
  // Keeps references: train, val and phi must outlive the estimator.
  DsfnEstimator(const Dataset& train, const Dataset& val, const FeatureMap& phi,
                DsfnSettings settings = {});
  std::shared_ptr<const MuModel> fit(const Policy& pi) override;
  // The seed of the next fits (network initialisation and batches).
  void set_seed(uint64_t seed) { settings_.seed = seed; }
  const DsfnSettings& settings() const { return settings_; }

 private:
  const FeatureMap& phi_;
  DsfnSettings settings_;
};

}  // namespace batchirl::irl
