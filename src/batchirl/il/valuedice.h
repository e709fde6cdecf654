// ValueDICE (Kostrikov, Nachum & Tompson 2020, "Imitation Learning via Off-Policy Distribution
// Matching", ICLR) in its offline form, for discrete actions: the policy π maximises, and ν
// minimises, the Donsker-Varadhan form of −KL(d^π ‖ d^E) written with the Bellman operator so
// that only expert transitions and initial states are needed,
//   J(π, ν) = log E_D[exp(e)] − (1 − α)(1 − γ)·E_{s0}[V(s0)] − α·E_D[e],
//   e = ν(s,a) − (1 − d)·γ·V(s′),   V(s) = Σ_a π(a|s)·ν(s,a),
// where D is the batch (the expert's transitions; online, α mixes in the replay buffer, and with
// the batch as the only buffer both terms use it) and s0 are the episode starts. With discrete
// actions V is an exact sum over π, so J is differentiable in π's logits with no sampling. π and
// ν take one simultaneous Adam step each per minibatch. The answer is the greedy policy
// argmax_a π(a|s) (logits as scores, a Q-network-shaped file); ν(s,a) − γ·V(s′) is, at the saddle
// point, log d^E/d^π: no reward is claimed.
//
// ν is the reference's critic: one output on [s | a], here with a one-hot a. Its gradient
// penalty is the reference's too, nu_reg 10 on (‖∇ν‖ − 1)² over ν's whole input at random
// interpolates, with one change for discrete actions. The reference interpolates (s, a) between
// two batch draws (offline both are the batch) and (s′, a′) likewise with a′ ~ π; here the first
// interpolates toward a uniformly drawn action, u·(s, a) + (1 − u)·(s̃, e_k), and a′ is π(·|s′)
// (the mean of the reference's one-hot sample). Why: with every interpolate's action on the
// expert's or the policy's, ν at the other actions is held by nothing, and on a chain task it
// ran off to 1e8 with the policy chasing it (the test keeps that ablation); with continuous
// actions the network's smoothness in a does that work. The penalty's parameter gradient is a
// central difference of parameter gradients (nn/gradient_penalty.h): this nn has no double
// backprop.
//
// Defaults: α = 0.1 (replay_regularization), γ = 0.99 (discount), actor lr 1e-5 and ν lr 1e-3,
// batch 256 (sample_batch_size; capped at the train split's size), nu_reg 10:
// google-research/value_dice train_eval.py and value_dice.py. Networks 2×64 ELU (the
// strict-batch protocol's; the paper's are 256-256 ReLU on MuJoCo) and 20 000 steps (the paper
// gives no offline discrete setting; fixed before any run). Not implemented: the actor's
// orthogonal regulariser (1e-4).
// Published (IQ-Learn Fig. 2, N = 1/3/7/10/15): CartPole 170/360/410/470/500, Acrobot
// −140/−110/−105/−75/−75, LunarLander −200/135/210/230/250.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/data/split.h"
#include "batchirl/il/q_network_training.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl::il {

struct ValueDiceSettings {
  std::vector<int> hidden = {64, 64};     // policy network, ELU, |A| logits
  std::vector<int> nu_hidden = {64, 64};  // ν network, ELU, on [s | one-hot a], one output
  double alpha = 0.1;                     // replay regularisation (the batch is the buffer)
  double gamma = 0.99;
  nn::AdamSettings adam{1e-5, 0.9, 0.999, 1e-8, false};     // the policy's (actor_lr 1e-5)
  nn::AdamSettings nu_adam{1e-3, 0.9, 0.999, 1e-8, false};  // ν's (nu_lr 1e-3)
  int batch_size = 256;
  int64_t steps = 20000;
  int64_t eval_every = 2000;
  double nu_gradient_penalty = 10.0;  // nu_reg; 0 = none
  double penalty_step = 1e-3;         // the penalty gradient's difference step (normalised units)
  bool normalize = true;              // z-score observations on the train split; false = raw
  double normalizer_clip = 5.0;
};
void validate(const ValueDiceSettings& s);
BATCHIRL_SETTINGS(ValueDiceSettings, hidden, nu_hidden, alpha, gamma, adam, nu_adam, batch_size,
                  steps, eval_every, nu_gradient_penalty, penalty_step, normalize, normalizer_clip)

// J on one batch of normalised inputs. With grads = true it adds dJ/dθ_ν to nu.grads() (ν
// descends J) and −dJ/dθ_π to policy.grads() (π ascends J); the caller zeroes both.
template <typename T>
class ValueDiceObjective {
 public:
  struct Terms {
    double total = 0, log_term = 0, initial = 0, replay = 0;  // total = log − initial − replay
  };
  explicit ValueDiceObjective(const ValueDiceSettings& s) : s_(s) {}
  Terms evaluate(nn::Network<T>& policy, nn::Network<T>& nu, const nn::ConstMatrixRef<T>& x,
                 std::span<const int> actions, const nn::ConstMatrixRef<T>& next,
                 std::span<const T> not_done, const nn::ConstMatrixRef<T>& starts, bool grads);
  // π(·|s′) of the last evaluate's rows (B × |A|), and π(·|s0) below them.
  const Eigen::MatrixXd& policy_probabilities() const { return pi_; }

 private:
  ValueDiceSettings s_;
  nn::RowMatrix<T> policy_rows_, pairs_, input_, d_logits_, d_nu_;
  Eigen::MatrixXd pi_;
};

struct ValueDiceModel {
  ValueDiceSettings settings;
  nn::Network<float> network;  // part "q": π's logits (the greedy policy's scores)
  nn::Network<float> nu;       // part "nu": ν(s, a) on [normalised s | one-hot a]
  nn::Normalizer normalizer;
  int obs_dim = 0, num_actions = 0;
  QTrainingHistory history;

  RowMatrixF logits(const RowMatrixF& obs) const;
  RowMatrixF nu_values(const RowMatrixF& obs) const;  // ν(s, a) of each action, N × |A|
  std::shared_ptr<rl::QPolicy> greedy_policy() const;
};

nn::Architecture valuedice_policy_architecture(const ValueDiceSettings& s, int obs_dim,
                                               int num_actions);
nn::Architecture valuedice_nu_architecture(const ValueDiceSettings& s, int obs_dim,
                                           int num_actions);

// ν's input for each row of x (normalised states) and each action: row r·|A| + a is [x_r | e_a].
template <typename T>
void nu_inputs(const nn::ConstMatrixRef<T>& x, int num_actions, nn::RowMatrix<T>& out);

// Policy from Pcg64(seed), then the minibatches (the shared loop); ν from
// Pcg64(seed + kValueDiceNuSeedOffset), the penalty's interpolates from
// Pcg64(seed + kValueDicePenaltySeedOffset). Error for bad settings or an empty, continuous or
// s′-less split. The loop's validation loss is J on the validation split.
inline constexpr uint64_t kValueDiceNuSeedOffset = 0x5eed'd1ce;
inline constexpr uint64_t kValueDicePenaltySeedOffset = 0x5eed'9a11;
ValueDiceModel train_valuedice(const Split& split, const ValueDiceSettings& s, uint64_t seed,
                               const std::function<void(const QTrainingHistory&)>& progress = {},
                               const QSelection& selection = {});

// The policy as a model file load_policy_file reads as its greedy policy (kind "valuedice") and
// ν beside it (kind "valuedice_nu").
void save_valuedice(const std::filesystem::path& policy_path, const std::filesystem::path& nu_path,
                    const ValueDiceModel& model);
ValueDiceModel load_valuedice(const std::filesystem::path& policy_path,
                              const std::filesystem::path& nu_path);

}  // namespace batchirl::il
