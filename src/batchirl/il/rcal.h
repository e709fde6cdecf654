// RCAL, Reward-regularized Classification for Apprenticeship Learning (Piot, Geist & Pietquin
// 2014, AAMAS; thesis §3.4.3): a score function Q(s,·) that classifies the expert's actions with a
// large margin, regularised so that the reward it implies through the Bellman optimality equation,
// R(s,a) = Q(s,a) − γ·max_b Q(s′,b), is small (sparse) on the data. Minimised over Q on
// minibatches of expert transitions (s, a, s′, terminated):
//   J(Q) = E[max_b (Q(s,b) + l(a,b)) − Q(s,a)] + λ·E[|Q(s,a) − (1 − d)·γ·max_b Q(s′,b)|],
//   l(a,b) = margin for b ≠ a, 0 for b = a.
// The paper's regulariser runs over every transition at hand (expert and non-expert); a strict
// batch has the expert's only, so both terms use the same transitions. Its subgradient flows
// through Q(s,a) and through max_b Q(s′,b) (J is one function of Q, no target network); where the
// max ties, the first maximiser takes it. The answer is the greedy policy argmax_a Q(s,a), and
// R is the recovered reward. The paper fits Q by boosting (regression trees) or as a linear
// function; here Q is the strict-batch protocol's network, 2×64 ELU (as IQ-Learn, EDM and AVRIL).
//
// Defaults: margin 1 (the paper's l); λ = 0.1 and gamma 0.99, chosen before any run and not
// tuned on a return (the paper sets λ per task; the λ ablation is in results/strict-batch); Adam
// 1e-3, batch 32, 10 000 steps (EDM's student training, `alg/edm` testing/il.py). No early
// stopping: the final network is returned, and the validation split is only evaluated.
// No published curve exists for RCAL on the strict-batch protocol (none of EDM's, AVRIL's or
// IQ-Learn's figures plots it).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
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

// torch.optim.Adam's defaults with lr 1e-3.
inline nn::AdamSettings rcal_adam() { return {1e-3, 0.9, 0.999, 1e-8, false}; }

struct RcalSettings {
  std::vector<int> hidden = {64, 64};  // ELU hidden layers, linear Q head
  double margin = 1.0;                 // l(a, b) for b ≠ a
  double lambda = 0.1;                 // weight of the reward (Bellman residual) L1 term
  double gamma = 0.99;
  nn::AdamSettings adam = rcal_adam();
  int batch_size = 32;
  int64_t steps = 10000;         // gradient steps, fixed (no early stopping)
  int64_t eval_every = 1000;     // validation loss and top-1 every this many steps (logged)
  bool normalize = true;         // z-score observations on the train split; false = raw
  double normalizer_clip = 5.0;  // z-scores clipped to ±clip; 0 = no clipping
};
// "lambda: must be >= 0, got -1": the caller adds the table path in front.
void validate(const RcalSettings& s);
BATCHIRL_SETTINGS(RcalSettings, hidden, margin, lambda, gamma, adam, batch_size, steps, eval_every,
                  normalize, normalizer_clip)

// J on one batch of normalised inputs, with its (sub)gradient when grads is true (added to
// net.grads()); in double for the gradient test.
template <typename T>
class RcalObjective {
 public:
  struct Terms {
    double total = 0, margin = 0, reward_l1 = 0;  // total = margin + λ·reward_l1
  };
  explicit RcalObjective(const RcalSettings& s) : s_(s) {}
  Terms evaluate(nn::Network<T>& net, const nn::ConstMatrixRef<T>& x, std::span<const int> actions,
                 const nn::ConstMatrixRef<T>& next, std::span<const T> not_done, bool grads);

 private:
  RcalSettings s_;
  nn::RowMatrix<T> input_, d_q_;
};

struct RcalModel {
  RcalSettings settings;
  nn::Network<float> network;  // one part "q": Q(s,·) of the normalised observation
  nn::Normalizer normalizer;
  int obs_dim = 0, num_actions = 0;
  QTrainingHistory history;

  // Raw observations (n × obs_dim); Error on a width mismatch.
  RowMatrixF q_values(const RowMatrixF& obs) const;
  // R(s,a) = Q(s,a) − (1 − terminated)·γ·max_b Q(s′,b) of each transition.
  std::vector<double> rewards(const RowMatrixF& obs, std::span<const int32_t> actions,
                              const RowMatrixF& next_obs,
                              std::span<const uint8_t> terminated) const;
  std::vector<double> rewards(const Dataset& d) const;
  std::shared_ptr<rl::QPolicy> greedy_policy() const;
};

// The score network: part "q", ELU hidden layers, |A| linear outputs (normc gain 1).
nn::Architecture rcal_architecture(const RcalSettings& s, int obs_dim, int num_actions);

// Trains on split.train, evaluates on split.validation; initialisation and minibatches from
// Pcg64(seed). Error for bad settings or a dataset that is empty, continuous or lacks s′.
RcalModel train_rcal(const Split& split, const RcalSettings& s, uint64_t seed,
                     const std::function<void(const QTrainingHistory&)>& progress = {},
                     const QSelection& selection = {});

// A Q-network model file that load_policy_file reads as the greedy policy; metadata kind "rcal"
// with the settings and history, so load_rcal gets the model back.
void save_rcal(const std::filesystem::path& path, const RcalModel& model);
RcalModel load_rcal(const std::filesystem::path& path);

}  // namespace batchirl::il
