#include "batchirl/il/valuedice.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl::il {
using nlohmann::json;

namespace {
QTrainingSpec valuedice_spec(const ValueDiceSettings& s) {
  return QTrainingSpec{.who = "valuedice",
                       .hidden = s.hidden,
                       .adam = s.adam,
                       .batch_size = s.batch_size,
                       .steps = s.steps,
                       .eval_every = s.eval_every,
                       .normalize = s.normalize,
                       .normalizer_clip = s.normalizer_clip,
                       .needs_starts = true};
}
}  // namespace

void validate(const ValueDiceSettings& s) {
  require(!s.nu_hidden.empty(), "nu_hidden: needs at least one layer");
  for (int h : s.nu_hidden) require(h > 0, "nu_hidden: widths must be > 0, got {}", h);
  require(std::isfinite(s.alpha) && s.alpha >= 0 && s.alpha < 1, "alpha: must be in [0, 1), got {}",
          s.alpha);
  require(std::isfinite(s.gamma) && s.gamma >= 0 && s.gamma < 1, "gamma: must be in [0, 1), got {}",
          s.gamma);
  require(std::isfinite(s.nu_adam.lr) && s.nu_adam.lr > 0, "nu_adam.lr: must be > 0, got {}",
          s.nu_adam.lr);
  require(s.nu_adam.eps > 0, "nu_adam.eps: must be > 0, got {}", s.nu_adam.eps);
  require(s.nu_adam.beta1 >= 0 && s.nu_adam.beta1 < 1 && s.nu_adam.beta2 >= 0 &&
              s.nu_adam.beta2 < 1,
          "nu_adam: betas must be in [0, 1), got {} and {}", s.nu_adam.beta1, s.nu_adam.beta2);
  validate(valuedice_spec(s));
}

nn::Architecture valuedice_policy_architecture(const ValueDiceSettings& s, int obs_dim,
                                               int num_actions) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  arch.parts.push_back(nn::mlp_part("q", s.hidden, num_actions, nn::Activation::kElu, 1.0));
  arch.validate("valuedice policy network");
  return arch;
}

nn::Architecture valuedice_nu_architecture(const ValueDiceSettings& s, int obs_dim,
                                           int num_actions) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  arch.parts.push_back(nn::mlp_part("q", s.nu_hidden, num_actions, nn::Activation::kElu, 1.0));
  arch.validate("valuedice nu network");
  return arch;
}

template <typename T>
typename ValueDiceObjective<T>::Terms ValueDiceObjective<T>::evaluate(
    nn::Network<T>& policy, nn::Network<T>& nu, const nn::ConstMatrixRef<T>& x,
    std::span<const int> actions, const nn::ConstMatrixRef<T>& next, std::span<const T> not_done,
    const nn::ConstMatrixRef<T>& starts, bool grads) {
  const Eigen::Index B = x.rows(), S = starts.rows();
  require(B > 0 && S > 0 && next.rows() == B && static_cast<Eigen::Index>(actions.size()) == B &&
              static_cast<Eigen::Index>(not_done.size()) == B,
          "valuedice objective: batch sizes disagree or no episode starts");
  // ν on [s; s′; s0]; the policy on [s′; s0], the only states whose V enters J.
  input_.resize(2 * B + S, x.cols());
  input_.topRows(B) = x;
  input_.middleRows(B, B) = next;
  input_.bottomRows(S) = starts;
  const nn::RowMatrix<T>& v = nu.forward(0, input_);
  const nn::RowMatrix<T>& logits = policy.forward(0, input_.bottomRows(B + S));
  const Eigen::Index A = v.cols();
  // π of policy row r (0..B+S), and V = Σ π·ν of the matching ν row B + r.
  Eigen::MatrixXd pi(B + S, A);
  Eigen::VectorXd value(B + S);
  for (Eigen::Index r = 0; r < B + S; ++r) {
    const double m = static_cast<double>(logits.row(r).maxCoeff());
    double sum = 0;
    for (Eigen::Index c = 0; c < A; ++c) sum += pi(r, c) = std::exp(logits(r, c) - m);
    pi.row(r) /= sum;
    value[r] = 0;
    for (Eigen::Index c = 0; c < A; ++c) value[r] += pi(r, c) * static_cast<double>(v(B + r, c));
  }
  const double alpha = s_.alpha, gamma = s_.gamma;
  Eigen::VectorXd e(B);
  for (Eigen::Index b = 0; b < B; ++b) {
    const int a = actions[static_cast<std::size_t>(b)];
    require(a >= 0 && a < A, "valuedice objective: action {} out of range", a);
    e[b] = static_cast<double>(v(b, a)) -
           gamma * static_cast<double>(not_done[static_cast<std::size_t>(b)]) * value[b];
  }
  const double e_max = e.maxCoeff();
  const Eigen::VectorXd w = (e.array() - e_max).exp();
  const double w_sum = w.sum();
  Terms t;
  t.log_term = e_max + std::log(w_sum) - std::log(static_cast<double>(B));
  t.initial = (1 - alpha) * (1 - gamma) * value.tail(S).mean();
  t.replay = alpha * e.mean();
  t.total = t.log_term - t.initial - t.replay;
  if (!grads) return t;
  d_nu_.setZero(2 * B + S, A);
  d_logits_.setZero(B + S, A);
  // dJ/dV of each policy row: through e for s′, through the initial term for s0.
  Eigen::VectorXd d_value(B + S);
  for (Eigen::Index b = 0; b < B; ++b) {
    const double g = w[b] / w_sum - alpha / static_cast<double>(B);  // dJ/de_b
    d_nu_(b, actions[static_cast<std::size_t>(b)]) += static_cast<T>(g);
    d_value[b] = -g * gamma * static_cast<double>(not_done[static_cast<std::size_t>(b)]);
  }
  for (Eigen::Index j = 0; j < S; ++j)
    d_value[B + j] = -(1 - alpha) * (1 - gamma) / static_cast<double>(S);
  for (Eigen::Index r = 0; r < B + S; ++r)
    for (Eigen::Index c = 0; c < A; ++c) {
      d_nu_(B + r, c) += static_cast<T>(d_value[r] * pi(r, c));
      // dV/dlogit_c = π_c·(ν_c − V); the policy ascends J, so its gradient is −dJ/dθ.
      d_logits_(r, c) = static_cast<T>(-d_value[r] * pi(r, c) *
                                       (static_cast<double>(v(B + r, c)) - value[r]));
    }
  nu.backward(0, d_nu_);
  policy.backward(0, d_logits_);
  return t;
}

template class ValueDiceObjective<float>;
template class ValueDiceObjective<double>;

ValueDiceModel train_valuedice(const Split& split, const ValueDiceSettings& s, uint64_t seed,
                               const std::function<void(const QTrainingHistory&)>& progress) {
  validate(s);
  const int obs_dim = std::max(split.train.obs_dim(), 1);
  const int num_actions = std::max(split.train.num_actions, 1);
  Pcg64 nu_rng(seed + kValueDiceNuSeedOffset);
  nn::Network<float> nu(valuedice_nu_architecture(s, obs_dim, num_actions), nu_rng);
  nn::Adam<float> nu_adam(s.nu_adam, nu.num_params());
  ValueDiceObjective<float> objective(s);
  // ν descends J inside the loss (its Adam steps right after its gradient); the policy ascends it
  // in the shared loop. The loop's loss is J itself, so the reported numbers are J.
  const QLoss loss = [&](nn::Network<float>& net, const QBatch& b, const nn::Network<float>*,
                         bool grads) {
    if (grads) nu.zero_grad();
    const double j =
        objective.evaluate(net, nu, b.x, b.actions, b.next, b.not_done, b.starts, grads).total;
    if (grads && std::isfinite(j)) nu_adam.step(nu.params(), nu.grads());
    return j;
  };
  TrainedQNetwork trained =
      train_q_network(split, valuedice_spec(s),
                      valuedice_policy_architecture(s, obs_dim, num_actions), loss, seed, progress);
  ValueDiceModel m = q_model_from<ValueDiceModel>(std::move(trained), s, split);
  m.nu = std::move(nu);
  return m;
}

RowMatrixF ValueDiceModel::logits(const RowMatrixF& obs) const {
  return network.predict(0, normalised_observations(normalizer, obs, obs_dim, "valuedice model"));
}

std::shared_ptr<rl::QPolicy> ValueDiceModel::greedy_policy() const {
  return std::make_shared<rl::QPolicy>(network, normalizer);
}

void save_valuedice(const std::filesystem::path& policy_path, const std::filesystem::path& nu_path,
                    const ValueDiceModel& model) {
  // ν first: a run directory whose policy file exists has its ν too.
  save_q_network(nu_path, model.nu, model.normalizer, json{{"kind", "valuedice_nu"}});
  save_q_model(policy_path, model, "valuedice");
}

ValueDiceModel load_valuedice(const std::filesystem::path& policy_path,
                              const std::filesystem::path& nu_path) {
  ValueDiceModel m = load_q_model<ValueDiceModel>(policy_path, "valuedice");
  LoadedQNetwork nu = load_q_network(nu_path, "valuedice_nu");
  require(nu.obs_dim == m.obs_dim && nu.num_actions == m.num_actions,
          "{}: architecture: not {}'s ν ({} inputs, {} outputs)", nu_path.string(),
          policy_path.string(), m.obs_dim, m.num_actions);
  m.nu = std::move(nu.network);
  return m;
}

}  // namespace batchirl::il
