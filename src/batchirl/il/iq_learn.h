// Offline IQ-Learn (Garg, Chakraborty, Cundy, Song & Ermon 2021, "IQ-Learn: Inverse soft-Q
// Learning for Imitation", NeurIPS; the offline / strict-batch setting of §5.1): one soft-Q
// network Q(s,·) learned from expert transitions only, with no reward and no simulator. It
// defines V(s) = α·log Σ_a exp(Q(s,a)/α), the policy π(a|s) = softmax(Q(s,·)/α) and the reward it
// implies, r(s,a) = Q(s,a) − γ·E_{s′}V(s′) (inverse soft Bellman operator). The objective,
// minimised over Q on minibatches of expert transitions (s, a, s′, d) with y = (1 − d)·γ·V(s′), is
//   L = −E[φ(r)] + value term + regulariser,   r = Q(s,a) − y,
// as the reference code computes it (Div99/IQ-Learn, iq_learn/iq.py, iq_loss):
//   value term "value_expert" (default; run_offline.sh method.loss=value_expert): E[V(s) − y] over
//     the same expert transitions;
//   value term "v0": (1 − γ)·E_{ρ0}[V(s0)]. The reference computes its "v0" on the minibatch's
//     expert states; here s0 are the train split's episode starts, what the formula (eq. 10) means;
//   divergence "chi2" (default; run_offline.sh method.chi=True): φ(r) = r and the regulariser
//     1/(4·chi2_alpha)·E[r²] on the expert transitions (the χ² divergence in its offline form);
//   divergence "tv": φ(r) = r and no regulariser (total variation);
//   W1 is TV with a Lipschitz constraint, which the reference enforces by its gradient penalty
//     (method.grad_pen, lambda_gp 10; SoftQNetwork.grad_pen): λ·mean over rows and actions of
//     (‖∂Q(·,a)/∂s‖ − 1)² at random interpolates between an expert and a policy batch. Offline both
//     are draws of the expert batch; here the partner of row r is another uniform draw from the
//     minibatch. gradient_penalty = λ turns it on (0, the reference's default, is off); its
//     parameter gradient is a central difference of parameter gradients (nn/gradient_penalty.h).
//     divergence = "tv" with gradient_penalty = 10 is W1.
// Terminal handling: d = terminated only; a truncated transition (time limit) bootstraps V(s′).
// As the reference (config.yaml train.use_target False), y takes the gradient through V(s′) of the
// online network; target_update_every > 0 uses a target copy (hard update, softq.yaml's
// critic_target_update_frequency 4) for V(s′) instead, without gradient.
//
// Defaults are the reference's for discrete control (file, key): batch 32 and γ 0.99
// (conf/config.yaml train.batch, gamma); Adam lr 1e-4, betas 0.9/0.999 (conf/agent/softq.yaml
// critic_lr, critic_betas; torch's eps 1e-8, paper form); temperature α = 0.01 (softq.yaml
// init_temp; scripts/run_offline.sh sets 0.001 for CartPole and LunarLander, Acrobot keeps 0.01);
// chi2_alpha 0.5 (conf/method/iq.yaml method.alpha); Q-network 64-64 ELU (agent/softq_models.py
// OfflineQNetwork, which conf/env/{cartpole,acrobot,lunarlander}.yaml select); 100 000 steps
// (conf/env/cartpole.yaml learn_steps 1e5; acrobot.yaml 2e5, lunarlander.yaml 1e6). Minibatches are
// drawn without replacement, capped at the train split's size (dataset/memory.py Memory.sample).
// Differences: observations are z-scored on the train split and clipped to ±5 (batchirl's
// convention, as TRIL; the reference feeds raw observations); weights are normc-initialised
// (torch: U(±1/√fan_in)); the final network is returned (the reference keeps the checkpoint with
// the best *online* evaluation return, which a batch method cannot see); validation loss and
// top-1 are reported, with no early stopping.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/data/dataset.h"
#include "batchirl/data/split.h"
#include "batchirl/il/q_network_training.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl::il {

enum class IqDivergence { kChi2, kTotalVariation };
BATCHIRL_ENUM(IqDivergence, {IqDivergence::kChi2, "chi2"}, {IqDivergence::kTotalVariation, "tv"})

enum class IqValueLoss { kValueExpert, kV0 };
BATCHIRL_ENUM(IqValueLoss, {IqValueLoss::kValueExpert, "value_expert"}, {IqValueLoss::kV0, "v0"})

// torch.optim.Adam's defaults with softq.yaml's lr: eps 1e-8 inside the bias-corrected form.
inline nn::AdamSettings iq_learn_adam() { return {1e-4, 0.9, 0.999, 1e-8, false}; }

struct IqLearnSettings {
  std::vector<int> hidden = {64, 64};  // ELU hidden layers (OfflineQNetwork), linear Q head
  double temperature = 0.01;           // entropy α of V and π (softq.yaml init_temp)
  double gamma = 0.99;                 // config.yaml gamma
  IqDivergence divergence = IqDivergence::kChi2;
  double chi2_alpha = 0.5;  // iq.yaml method.alpha: weight 1/(4·chi2_alpha) of E[r²]
  IqValueLoss value_loss = IqValueLoss::kValueExpert;
  double gradient_penalty = 0.0;    // λ of the gradient penalty (lambda_gp); 0 = none
  double penalty_step = 1e-3;       // its gradient's difference step (normalised units)
  int64_t target_update_every = 0;  // 0: no target network (config.yaml train.use_target False)
  nn::AdamSettings adam = iq_learn_adam();
  int batch_size = 32;
  int64_t steps = 100000;     // gradient steps, fixed (no early stopping)
  int64_t eval_every = 5000;  // validation loss and top-1 every this many steps (logged)
  // z-score observations on the train split (batchirl's convention); false = raw observations,
  // as the reference feeds them.
  bool normalize = true;
  double normalizer_clip = 5.0;  // z-scores clipped to ±clip; 0 = no clipping
};
// "temperature: must be > 0, got 0": the caller adds the table path in front.
void validate(const IqLearnSettings& s);
BATCHIRL_SETTINGS(IqLearnSettings, hidden, temperature, gamma, divergence, chi2_alpha, value_loss,
                  gradient_penalty, penalty_step, target_update_every, adam, batch_size, steps,
                  eval_every, normalize, normalizer_clip)

using IqLearnHistory = QTrainingHistory;

// The objective on one batch of normalised inputs, with its gradient (used by training and, in
// double precision, by the gradient test). Buffers are reused between calls.
template <typename T>
class IqObjective {
 public:
  struct Terms {
    double total = 0, softq = 0, value = 0, chi2 = 0;  // total = softq + value + chi2
    double mean_reward = 0;                            // E[r] over the batch
  };
  explicit IqObjective(const IqLearnSettings& s) : s_(s) {}
  // x, next: normalised (batch × obs_dim); not_done[b] = 1 − terminated; starts: normalised
  // episode starts (used by value_loss v0 only). target: V(s′) from this network (no gradient)
  // instead of net's when non-null. With grads = true, adds dL/dθ to net.grads() (the caller
  // zeroes them).
  Terms evaluate(nn::Network<T>& net, const nn::ConstMatrixRef<T>& x, std::span<const int> actions,
                 const nn::ConstMatrixRef<T>& next, std::span<const T> not_done,
                 const nn::ConstMatrixRef<T>& starts, const nn::Network<T>* target, bool grads);

 private:
  IqLearnSettings s_;
  nn::RowMatrix<T> input_, probs_, d_q_, target_q_;
};

struct IqLearnModel {
  IqLearnSettings settings;
  nn::Network<float> network;  // one part "q": Q(s,·) of the normalised observation
  nn::Normalizer normalizer;
  int obs_dim = 0, num_actions = 0;
  IqLearnHistory history;

  // Each takes raw observations (n × obs_dim); Error on a width mismatch or a bad action.
  RowMatrixF q_values(const RowMatrixF& obs) const;
  // V(s) = α·log Σ_a exp(Q(s,a)/α) (in double, shifted by the row max).
  Eigen::VectorXd values(const RowMatrixF& obs) const;
  // π(·|s) = softmax(Q(s,·)/α).
  RowMatrixF policy_probabilities(const RowMatrixF& obs) const;
  // The recovered reward r(s,a) = Q(s,a) − (1 − terminated)·γ·V(s′) of each transition.
  std::vector<double> rewards(const RowMatrixF& obs, std::span<const int32_t> actions,
                              const RowMatrixF& next_obs,
                              std::span<const uint8_t> terminated) const;
  std::vector<double> rewards(const Dataset& d) const;  // of every transition of d
  // The greedy policy argmax_a Q(s,a) (= argmax of π), as the model file holds it.
  std::shared_ptr<rl::QPolicy> greedy_policy() const;
};

// The Q-network: part "q", ELU hidden layers, |A| linear outputs (normc gain 1).
nn::Architecture iq_learn_architecture(const IqLearnSettings& s, int obs_dim, int num_actions);

// Called at every evaluation with the history so far (for progress lines).
using IqProgress = std::function<void(const IqLearnHistory&)>;

// Trains on split.train (expert transitions; raw observations, normalised here), evaluates on
// split.validation; initialisation and minibatches from Pcg64(seed), the gradient penalty's
// interpolates from Pcg64(seed + kIqLearnPenaltySeedOffset). Error for bad settings or a
// dataset that is empty, continuous or lacks next observations.
inline constexpr uint64_t kIqLearnPenaltySeedOffset = 0x5eed'91e4;
IqLearnModel train_iq_learn(const Split& split, const IqLearnSettings& s, uint64_t seed,
                            const IqProgress& progress = {}, const QSelection& selection = {});

// A model file (nn/model_io.h) that load_policy_file reads as a greedy Q-network; the metadata
// records kind "iq_learn", the settings and the history, so load_iq_learn gets the model back.
void save_iq_learn(const std::filesystem::path& path, const IqLearnModel& model);
IqLearnModel load_iq_learn(const std::filesystem::path& path);

}  // namespace batchirl::il
