// The differentiable side of TRPO's policies: an MLP in double precision whose output is the
// parameters of a categorical (softmax over logits) or diagonal Gaussian (mean, state-independent
// log-std) distribution, with the quantities a natural-gradient step needs — log-probabilities,
// the surrogate and its gradient, the mean KL and its gradient, and Fisher-vector products
// F·v = (1/N) Σ_i J_iᵀ M_i J_i v, where J_i is the Jacobian of sample i's distribution
// parameters in θ and M_i the analytic Fisher of the output distribution (softmax: diag(p) − ppᵀ
// on the logits; Gaussian: 1/σ² on the mean, 2 on each log σ). J·v is computed by forward mode
// (jvp), Jᵀ·u by reverse mode, so F is never formed and no second derivative is
// finite-differenced. FisherOperator does both on activations cached once per batch: the
// parameters stay fixed over the 10 CG products, so each costs matrix products only (no tanh,
// no allocation); that took the CartPole-v1 learning test from 9.0 s to 5.0 s. At θ = θ_old
// this F is exactly the Hessian of the mean KL (the Gauss-Newton remainder vanishes because
// ∂KL/∂(output) = 0 there), which is what the tests check.
//
// For acting, policy() gives a float snapshot implementing batchirl::Policy (CategoricalMlpPolicy
// below, or rl/gaussian_policy.h's GaussianPolicy, whose network layout — part "mean", vector
// "log_std" — this model shares), so rollouts and evaluation use the ordinary code paths.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "batchirl/core/action_space.h"
#include "batchirl/core/types.h"
#include "batchirl/nn/architecture.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/policy.h"

namespace batchirl::rl {

enum class TrpoPolicyKind { kCategorical, kGaussian };

// π(·|s) = softmax(logits(s)) with the network's part "logits" on the (normalised) observation:
// the float Policy a categorical TRPO policy acts through. Sampling is Policy's default (one
// uniform draw per row, inverse CDF), greedy the argmax.
class CategoricalMlpPolicy : public Policy {
 public:
  // Error unless network has a part "logits" on the network input, or if the normaliser's
  // width differs from the input.
  explicit CategoricalMlpPolicy(nn::Network<float> network,
                                std::optional<nn::Normalizer> normalizer = std::nullopt);
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  std::string name() const override { return "categorical"; }
  const nn::Network<float>& network() const { return network_; }

 private:
  nn::Network<float> network_;
  std::optional<nn::Normalizer> normalizer_;
  int part_ = 0, obs_dim_ = 0, num_actions_ = 0;
};

// The distribution parameters of a batch, in double: logits and probabilities (categorical), or
// mean and the shared log σ (Gaussian).
struct TrpoDist {
  RowMatrixD out;           // logits (n × |A|) or mean (n × act_dim)
  RowMatrixD probs;         // categorical: softmax(out); empty for a Gaussian
  Eigen::VectorXd log_std;  // Gaussian: act_dim; empty for a categorical
  Eigen::Index rows() const { return out.rows(); }
};

class TrpoPolicyModel {
 public:
  // A fresh model: categorical over space.n() actions or Gaussian over space.dim() dimensions,
  // hidden widths with tanh, a linear head initialised normc(0.01) (near-uniform / near-zero
  // mean at the start, as the authors' code), log σ starting at log_std_init.
  TrpoPolicyModel(const ActionSpace& space, int obs_dim, const std::vector<int>& hidden,
                  double log_std_init, uint64_t seed);

  TrpoPolicyKind kind() const { return kind_; }
  int obs_dim() const { return net_.architecture().input_dim; }
  // |A| (categorical) or the action dimension (Gaussian).
  int out_dim() const { return out_dim_; }
  Eigen::Index num_params() const { return net_.num_params(); }
  const Eigen::VectorXd& params() const { return net_.params(); }
  void set_params(const Eigen::VectorXd& theta);
  const nn::Network<double>& network() const { return net_; }

  // All of the following take normalised observations x (n × obs_dim).
  TrpoDist dist(const RowMatrixD& x);
  // log π(a_i|s_i), in double (actions as Policy::act gives them: indices or Box rows).
  Eigen::VectorXd log_prob(const TrpoDist& d, const ActionBatch& actions) const;
  // Mean over rows of KL(old_i ‖ cur_i).
  static double mean_kl(const TrpoDist& old, const TrpoDist& cur);
  // Mean over rows of the entropy of d.
  static double mean_entropy(const TrpoDist& d);

  // Surrogate L(θ) = mean_i A_i · π_θ(a_i|s_i) / π_old(a_i|s_i) at the current parameters, its
  // gradient into *grad (if not null).
  double surrogate(const RowMatrixD& x, const ActionBatch& actions, const Eigen::VectorXd& adv,
                   const Eigen::VectorXd& old_log_prob, Eigen::VectorXd* grad = nullptr);
  // Mean KL(old ‖ π_θ) at the current parameters, its gradient in θ into *grad (if not null).
  double kl(const RowMatrixD& x, const TrpoDist& old, Eigen::VectorXd* grad = nullptr);

  // J·v: the directional derivative of the distribution parameters (out, and log σ for a
  // Gaussian) along v in parameter space, by forward mode through the layers.
  RowMatrixD jvp(const RowMatrixD& x, const Eigen::VectorXd& v, Eigen::VectorXd* log_std_dir) const;
  // F·v at the current parameters (no damping; the caller adds it). One product; for many on the
  // same batch use FisherOperator.
  Eigen::VectorXd fisher_vector_product(const RowMatrixD& x, const Eigen::VectorXd& v) const;

  // A float snapshot for acting, normalising raw observations with normalizer.
  std::shared_ptr<Policy> policy(const std::optional<nn::Normalizer>& normalizer) const;

 private:
  // dL/dθ for dL/d(out) (n × out_dim, already divided by n) and dL/d(log σ), in θ's layout.
  // Precondition: the network's last forward of the policy part was dist(x) of this batch at the
  // current parameters (its cached activations are what backward uses).
  Eigen::VectorXd backprop(const RowMatrixD& d_out, const Eigen::VectorXd* d_log_std);

  TrpoPolicyKind kind_;
  nn::Network<double> net_;
  int part_ = 0, out_dim_ = 0;
};

// F·v for a fixed model and batch x (n × obs_dim, normalised): the forward pass is run once at
// construction and its activations kept. The model's parameters must not change while this
// lives (it reads its weights in place). Not thread-safe (scratch buffers are reused).
class FisherOperator {
 public:
  FisherOperator(const TrpoPolicyModel& model, const RowMatrixD& x);
  // F·v, in the model's parameter layout.
  Eigen::VectorXd operator()(const Eigen::VectorXd& v) const;
  // J·v on the distribution's output (logits or mean), n × out_dim; log_std_dir (if not null)
  // gets v's log σ block (empty for a categorical).
  const RowMatrixD& jvp(const Eigen::VectorXd& v, Eigen::VectorXd* log_std_dir = nullptr) const;
  // Jᵀ·u for u = dL/d(output) (n × out_dim): dL/dθ of the layers (the log σ block is zero).
  Eigen::VectorXd vjp(const RowMatrixD& u) const;

 private:
  const nn::Network<double>* net_;
  TrpoPolicyKind kind_;
  int part_;
  std::vector<RowMatrixD> h_;      // h_[0] = x, h_[l + 1] = output of layer l
  std::vector<RowMatrixD> deriv_;  // act'(z_l), empty for a linear layer
  std::vector<Eigen::Index> w_off_, b_off_;
  Eigen::Index ls_off_ = -1;
  RowMatrixD probs_;            // categorical
  Eigen::RowVectorXd inv_var_;  // Gaussian: 1/σ²
  mutable RowMatrixD t_, tz_, da_, dz_;
};

// ---- TRPO policies as files ----
// The metadata kind tag of a TRPO policy file; methods/method.h's load_policy_file dispatches on
// it. The file is an ordinary nn::save_model file (float64, so a checkpoint loses nothing) with
// the observation normaliser in /normalizer and metadata
//   {"kind": "trpo", "distribution": "categorical" | "gaussian", ...extra}
// so scripts/batchirl_policy.py and `batchirl eval --model` read it like any other model.
inline constexpr const char* kTrpoPolicyKind = "trpo";

// Writes atomically; extra (an object, may be empty) is merged into the metadata (e.g. the run's
// settings, the iteration). Error naming the path on failure.
void save_trpo_policy(const std::filesystem::path& path, const TrpoPolicyModel& model,
                      const std::optional<nn::Normalizer>& normalizer,
                      const std::string& extra_metadata_json = "{}");
// The acting policy of such a file (CategoricalMlpPolicy or GaussianPolicy with its normaliser),
// the same float snapshot TrpoPolicyModel::policy gives. Error naming the file if its kind is not
// "trpo" or its network is not a TRPO policy's.
std::shared_ptr<Policy> load_trpo_policy(const std::filesystem::path& path);
// The double model and normaliser back (for resuming training). Error as above, or if the file's
// network does not fit (space, obs_dim, hidden).
void load_trpo_model(const std::filesystem::path& path, TrpoPolicyModel& model,
                     std::optional<nn::Normalizer>& normalizer);

}  // namespace batchirl::rl
