// EDM, energy-based distribution matching (Jarrett, Bica & van der Schaar 2020, "Strictly Batch
// Imitation Learning by Energy-based Distribution Matching", NeurIPS): one network f(s, ·) is at
// once the policy, π(a|s) = softmax(f(s, ·))_a, and an energy-based model of the expert's state
// occupancy, ρ(s) ∝ exp(LSE_a f(s, a)) (JEM's reading of a classifier's logits). It minimises
//   L = CE(f(s), a) + w·(δ + δ²),   δ = E_{s̃ ~ SGLD}[LSE f(s̃)] − E_{s ~ D}[LSE f(s)],
// on minibatches of the expert's (s, a): the classification term fits π, the contrastive term
// raises ρ on the data and lowers it on the model's own samples s̃. The samples come from
// persistent SGLD: a buffer of states, initialised U(lo, hi); each step draws a batch of buffer
// rows (each replaced by a fresh U(lo, hi) draw with probability reinit), runs sgld_steps of
// s̃ ← s̃ + step·∇_s LSE f(s̃) + noise·N(0, I), and writes them back. No gradient flows through
// the samples. The answer is the greedy policy argmax_a f(s, a); LSE f is the learned
// (unnormalised) log occupancy. EDM needs no next states.
//
// Defaults, from the reference code (vanderschaarlab/mlforhealthlabpub alg/edm, testing/il.py and
// student/edm_student.py): 2×64 ELU, Adam 1e-3 (β 0.9, 0.999), batch 32, 10 000 steps, SGLD
// buffer 10 000, step 0.01, noise 0.01, 20 steps, reinit 0.05, U(−1, 1), w = 1 (the reference's
// loss is CE + δ + δ²), and raw observations, as the reference feeds them: SGLD's U(−1, 1) start
// and 0.01 step are in the data's own units. normalize = true z-scores them on the train split
// instead (U(−1, 1) is then in units of the data's spread): batchirl's default until session 15,
// changed after results/strict-batch/ measured raw ahead on CartPole from N = 7 by about 100
// (470–482 against 363–372) and within noise of z-scored on Acrobot. Published (IQ-Learn Fig. 2, N
// = 1/3/7/10/15): CartPole 220/450/495/500/500, Acrobot −125/−75/…, LunarLander 0/195/240/245/250.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/core/settings.h"
#include "batchirl/data/split.h"
#include "batchirl/il/q_network_training.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl::il {

struct EdmSettings {
  std::vector<int> hidden = {64, 64};  // ELU hidden layers, |A| linear logits
  double occupancy_weight = 1.0;       // w; 0 = the classification term alone (the ablation)
  int sgld_buffer_size = 10000;
  double sgld_step = 0.01;  // SGLD_LEARN_RATE
  double sgld_noise = 0.01;
  int sgld_steps = 20;
  double sgld_reinit = 0.05;
  double sgld_init_low = -1.0, sgld_init_high = 1.0;
  nn::AdamSettings adam{1e-3, 0.9, 0.999, 1e-8, false};
  int batch_size = 32;
  int64_t steps = 10000;
  int64_t eval_every = 1000;
  bool normalize = false;  // raw observations (the reference's); true = z-scored on the train split
  double normalizer_clip = 5.0;
};
void validate(const EdmSettings& s);
BATCHIRL_SETTINGS(EdmSettings, hidden, occupancy_weight, sgld_buffer_size, sgld_step, sgld_noise,
                  sgld_steps, sgld_reinit, sgld_init_low, sgld_init_high, adam, batch_size, steps,
                  eval_every, normalize, normalizer_clip)

// L on one batch of normalised states x with actions, and SGLD samples (none: the cross-entropy
// alone); with grads it adds dL/dθ to net.grads(). In double for the gradient test.
template <typename T>
class EdmObjective {
 public:
  struct Terms {
    double total = 0, cross_entropy = 0, delta = 0;  // total = CE + w·(δ + δ²)
  };
  explicit EdmObjective(const EdmSettings& s) : s_(s) {}
  Terms evaluate(nn::Network<T>& net, const nn::ConstMatrixRef<T>& x, std::span<const int> actions,
                 const nn::ConstMatrixRef<T>& samples, bool grads);

 private:
  EdmSettings s_;
  nn::RowMatrix<T> input_, d_logits_;
};

// Persistent SGLD on LSE f (in normalised state units), from its own generator.
class EdmSampler {
 public:
  EdmSampler(const EdmSettings& s, int obs_dim, uint64_t seed);
  // A batch of samples under net's current LSE f; net's parameter gradients are left dirty.
  const RowMatrixF& sample(nn::Network<float>& net, int batch);
  const RowMatrixF& buffer() const { return buffer_; }

 private:
  void uniform_row(Eigen::Index r, RowMatrixF& m);
  EdmSettings s_;
  Pcg64 rng_;
  RowMatrixF buffer_, x_, d_out_;
  std::vector<Eigen::Index> rows_;
};

struct EdmModel {
  EdmSettings settings;
  nn::Network<float> network;  // one part "q": f(s, ·) of the normalised observation
  nn::Normalizer normalizer;
  int obs_dim = 0, num_actions = 0;
  QTrainingHistory history;

  RowMatrixF logits(const RowMatrixF& obs) const;
  // LSE_a f(s, a): the learned log occupancy, up to a constant.
  std::vector<double> log_occupancy(const RowMatrixF& obs) const;
  std::shared_ptr<rl::QPolicy> greedy_policy() const;
};

nn::Architecture edm_architecture(const EdmSettings& s, int obs_dim, int num_actions);

// Initialisation and minibatches from Pcg64(seed), SGLD from Pcg64(seed + kEdmSgldSeedOffset).
// The loop's validation loss is the cross-entropy alone (the SGLD samples are no property of the
// validation split). Error for bad settings or an empty or continuous split. Next states are not
// needed.
inline constexpr uint64_t kEdmSgldSeedOffset = 0x5eed'e0b1;
EdmModel train_edm(const Split& split, const EdmSettings& s, uint64_t seed,
                   const std::function<void(const QTrainingHistory&)>& progress = {},
                   const QSelection& selection = {});

// A Q-network model file (kind "edm") that load_policy_file reads as the greedy policy.
void save_edm(const std::filesystem::path& path, const EdmModel& model);
EdmModel load_edm(const std::filesystem::path& path);

}  // namespace batchirl::il
