// AVRIL, approximate variational reward imitation learning (Chan & van der Schaar 2021, "Scalable
// Bayesian Inverse Reinforcement Learning", ICLR): a variational posterior over the reward,
// q(R|s) = N(μ(s), σ(s)²) from an encoder network, and a Q-network whose softmax is the expert's
// policy, trained jointly on expert transitions by minimising the negative ELBO
//   L = −E[log softmax(Q(s,·))_a] + E[KL(N(μ, σ²) ‖ N(0, 1))] − λ·E[log N(δ; μ(s), σ(s)²)],
//   δ = Q(s,a) − (1 − d)·γ·Q(s′, a′),
// so that the TD error of Q is a likely reward under the posterior (the Bellman constraint). The
// answer is the greedy policy argmax_a Q(s,a); the reward is the posterior mean μ(s) (state-only
// by default, as the reference's `state_only=True`; μ(s,a) with state_only = false).
//
// From the reference code (XanderJC/scalable-birl, sbirl/models.py): encoder and Q-network 2×64
// ELU (encoder_model, q_network_model); λ = 1 (the three terms are summed); Adam lr 1e-4, batch
// 64, 5000 iterations (train(), __main__). Differences, decided here:
// - a′: the reference takes the demonstrator's next action; the strict-batch data keeps every k-th
//   step, so the next step's action is not in the data. Q(s′, a′) is the expectation under the
//   model's own policy, Σ_a′ softmax(Q(s′,·))_a′·Q(s′,a′) (expected SARSA on the same policy).
// - γ and terminals: the reference's δ = Q(s,a) − Q(s′,a′) has no discount and no terminal
//   mask; here γ = 0.99 and a terminated s′ contributes 0 (a truncated one bootstraps).
// - minibatches are drawn without replacement per step (the reference walks a per-epoch shuffle);
//   observations are z-scored on the train split (normalize = false: raw, as the reference);
//   weights are normc-initialised. The final networks are returned, no early stopping.
// Published (IQ-Learn Fig. 2, N = 1/3/7/10/15 on the strict-batch protocol): CartPole
// 380/430/410/425/500, Acrobot −300/−150/−95/−75/−75, LunarLander −120/105/200/220/230.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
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

// jax.experimental.optimizers.adam(1e-4): b1 0.9, b2 0.999, eps 1e-8.
inline nn::AdamSettings avril_adam() { return {1e-4, 0.9, 0.999, 1e-8, false}; }

struct AvrilSettings {
  std::vector<int> hidden = {64, 64};          // Q-network ELU layers, linear |A| outputs
  std::vector<int> encoder_hidden = {64, 64};  // reward encoder ELU layers
  bool state_only = true;                      // q(R|s); false: q(R|s,a)
  double lambda = 1.0;                         // weight of the TD-error likelihood
  double gamma = 0.99;
  nn::AdamSettings adam = avril_adam();
  int batch_size = 64;
  int64_t steps = 5000;
  int64_t eval_every = 500;
  bool normalize = true;  // z-score observations on the train split; false = raw
  double normalizer_clip = 5.0;
};
void validate(const AvrilSettings& s);
BATCHIRL_SETTINGS(AvrilSettings, hidden, encoder_hidden, state_only, lambda, gamma, adam,
                  batch_size, steps, eval_every, normalize, normalizer_clip)

// The negative ELBO on one batch of normalised inputs; with grads = true, adds its gradient to
// q_net.grads() and encoder.grads() (the caller zeroes them).
template <typename T>
class AvrilObjective {
 public:
  struct Terms {
    double total = 0, nll = 0, kl = 0, td_nll = 0;  // total = nll + kl + λ·td_nll
  };
  explicit AvrilObjective(const AvrilSettings& s) : s_(s) {}
  Terms evaluate(nn::Network<T>& q_net, nn::Network<T>& encoder, const nn::ConstMatrixRef<T>& x,
                 std::span<const int> actions, const nn::ConstMatrixRef<T>& next,
                 std::span<const T> not_done, bool grads);

 private:
  AvrilSettings s_;
  nn::RowMatrix<T> input_, d_q_, d_e_;
};

struct AvrilModel {
  AvrilSettings settings;
  nn::Network<float> network;  // part "q": Q(s,·) (policy logits) of the normalised observation
  nn::Network<float> encoder;  // part "reward": μ and log σ (per action unless state_only)
  nn::Normalizer normalizer;
  int obs_dim = 0, num_actions = 0;
  QTrainingHistory history;

  RowMatrixF q_values(const RowMatrixF& obs) const;
  // The posterior mean reward μ(s, a) of each (s, a) (μ(s) when state_only); Error on a width
  // mismatch or an action out of range.
  std::vector<double> reward_means(const RowMatrixF& obs, std::span<const int32_t> actions) const;
  std::shared_ptr<rl::QPolicy> greedy_policy() const;
};

nn::Architecture avril_q_architecture(const AvrilSettings& s, int obs_dim, int num_actions);
nn::Architecture avril_encoder_architecture(const AvrilSettings& s, int obs_dim, int num_actions);

// Q-network from Pcg64(seed) then the minibatches from it (the shared loop); the encoder from
// Pcg64(seed + kAvrilEncoderSeedOffset). Error for bad settings or an empty, continuous or
// s′-less split.
inline constexpr uint64_t kAvrilEncoderSeedOffset = 0x5eed'0e4c;
AvrilModel train_avril(const Split& split, const AvrilSettings& s, uint64_t seed,
                       const std::function<void(const QTrainingHistory&)>& progress = {},
                       const QSelection& selection = {});

// The Q-network as a model file load_policy_file reads as the greedy policy (metadata kind
// "avril", settings, history) and the encoder beside it (kind "avril_reward").
void save_avril(const std::filesystem::path& q_path, const std::filesystem::path& encoder_path,
                const AvrilModel& model);
AvrilModel load_avril(const std::filesystem::path& q_path,
                      const std::filesystem::path& encoder_path);

}  // namespace batchirl::il
