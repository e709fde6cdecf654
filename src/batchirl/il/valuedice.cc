#include "batchirl/il/valuedice.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/nn/gradient_penalty.h"
#include "batchirl/nn/model_io.h"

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
  require(std::isfinite(s.nu_gradient_penalty) && s.nu_gradient_penalty >= 0,
          "nu_gradient_penalty: must be >= 0, got {}", s.nu_gradient_penalty);
  require(std::isfinite(s.penalty_step) && s.penalty_step > 0, "penalty_step: must be > 0, got {}",
          s.penalty_step);
  require(s.nu_adam.eps > 0, "nu_adam.eps: must be > 0, got {}", s.nu_adam.eps);
  require(
      s.nu_adam.beta1 >= 0 && s.nu_adam.beta1 < 1 && s.nu_adam.beta2 >= 0 && s.nu_adam.beta2 < 1,
      "nu_adam: betas must be in [0, 1), got {} and {}", s.nu_adam.beta1, s.nu_adam.beta2);
  validate(valuedice_spec(s));
}

nn::Architecture valuedice_policy_architecture(const ValueDiceSettings& s, int obs_dim,
                                               int num_actions) {
  return elu_q_architecture(s.hidden, obs_dim, num_actions, "valuedice policy network");
}

nn::Architecture valuedice_nu_architecture(const ValueDiceSettings& s, int obs_dim,
                                           int num_actions) {
  nn::Architecture arch;
  arch.input_dim = obs_dim + num_actions;
  arch.parts.push_back(nn::mlp_part("nu", s.nu_hidden, 1, nn::Activation::kElu, 1.0));
  arch.validate("valuedice nu network");
  return arch;
}

template <typename T>
void nu_inputs(const nn::ConstMatrixRef<T>& x, int num_actions, nn::RowMatrix<T>& out) {
  const Eigen::Index d = x.cols();
  out.setZero(x.rows() * num_actions, d + num_actions);
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    for (int a = 0; a < num_actions; ++a) {
      out.row(r * num_actions + a).head(d) = x.row(r);
      out(r * num_actions + a, d + a) = 1;
    }
}
template void nu_inputs(const nn::ConstMatrixRef<float>&, int, nn::RowMatrix<float>&);
template void nu_inputs(const nn::ConstMatrixRef<double>&, int, nn::RowMatrix<double>&);

template <typename T>
typename ValueDiceObjective<T>::Terms ValueDiceObjective<T>::evaluate(
    nn::Network<T>& policy, nn::Network<T>& nu, const nn::ConstMatrixRef<T>& x,
    std::span<const int> actions, const nn::ConstMatrixRef<T>& next, std::span<const T> not_done,
    const nn::ConstMatrixRef<T>& starts, bool grads) {
  const Eigen::Index B = x.rows(), S = starts.rows(), d = x.cols();
  require(B > 0 && S > 0 && next.rows() == B && static_cast<Eigen::Index>(actions.size()) == B &&
              static_cast<Eigen::Index>(not_done.size()) == B,
          "valuedice objective: batch sizes disagree or no episode starts");
  // The policy on [s′; s0], the only states whose V enters J.
  policy_rows_.resize(B + S, d);
  policy_rows_.topRows(B) = next;
  policy_rows_.bottomRows(S) = starts;
  const nn::RowMatrix<T>& logits = policy.forward(0, policy_rows_);
  const Eigen::Index A = logits.cols();
  // ν on (s_b, a_b) in rows 0..B, then on (z_r, e_k) in row B + r·A + k for policy row r.
  nu_inputs<T>(policy_rows_, static_cast<int>(A), pairs_);
  input_.resize(B + pairs_.rows(), d + A);
  input_.topRows(B).setZero();
  input_.topLeftCorner(B, d) = x;
  input_.bottomRows(pairs_.rows()) = pairs_;
  for (Eigen::Index b = 0; b < B; ++b) {
    const int a = actions[static_cast<std::size_t>(b)];
    require(a >= 0 && a < A, "valuedice objective: action {} out of range", a);
    input_(b, d + a) = 1;
  }
  const nn::RowMatrix<T>& v = nu.forward(0, input_);
  auto nu_at = [&](Eigen::Index r, Eigen::Index k) {
    return static_cast<double>(v(B + r * A + k, 0));
  };
  pi_.resize(B + S, A);
  Eigen::VectorXd value(B + S);
  for (Eigen::Index r = 0; r < B + S; ++r) {
    const double m = static_cast<double>(logits.row(r).maxCoeff());
    double sum = 0;
    for (Eigen::Index c = 0; c < A; ++c) sum += pi_(r, c) = std::exp(logits(r, c) - m);
    pi_.row(r) /= sum;
    value[r] = 0;
    for (Eigen::Index c = 0; c < A; ++c) value[r] += pi_(r, c) * nu_at(r, c);
  }
  const double alpha = s_.alpha, gamma = s_.gamma;
  Eigen::VectorXd e(B);
  for (Eigen::Index b = 0; b < B; ++b)
    e[b] = static_cast<double>(v(b, 0)) -
           gamma * static_cast<double>(not_done[static_cast<std::size_t>(b)]) * value[b];
  const double e_max = e.maxCoeff();
  const Eigen::VectorXd w = (e.array() - e_max).exp();
  const double w_sum = w.sum();
  Terms t;
  t.log_term = e_max + std::log(w_sum) - std::log(static_cast<double>(B));
  t.initial = (1 - alpha) * (1 - gamma) * value.tail(S).mean();
  t.replay = alpha * e.mean();
  t.total = t.log_term - t.initial - t.replay;
  if (!grads) return t;
  d_nu_.setZero(input_.rows(), 1);
  d_logits_.setZero(B + S, A);
  // dJ/dV of each policy row: through e for s′, through the initial term for s0.
  Eigen::VectorXd d_value(B + S);
  for (Eigen::Index b = 0; b < B; ++b) {
    const double g = w[b] / w_sum - alpha / static_cast<double>(B);  // dJ/de_b
    d_nu_(b, 0) = static_cast<T>(g);
    d_value[b] = -g * gamma * static_cast<double>(not_done[static_cast<std::size_t>(b)]);
  }
  for (Eigen::Index j = 0; j < S; ++j)
    d_value[B + j] = -(1 - alpha) * (1 - gamma) / static_cast<double>(S);
  for (Eigen::Index r = 0; r < B + S; ++r)
    for (Eigen::Index c = 0; c < A; ++c) {
      d_nu_(B + r * A + c, 0) = static_cast<T>(d_value[r] * pi_(r, c));
      // dV/dlogit_c = π_c·(ν_c − V); the policy ascends J, so its gradient is −dJ/dθ.
      d_logits_(r, c) = static_cast<T>(-d_value[r] * pi_(r, c) * (nu_at(r, c) - value[r]));
    }
  nu.backward(0, d_nu_);
  policy.backward(0, d_logits_);
  return t;
}

template class ValueDiceObjective<float>;
template class ValueDiceObjective<double>;

ValueDiceModel train_valuedice(const Split& split, const ValueDiceSettings& s, uint64_t seed,
                               const std::function<void(const QTrainingHistory&)>& progress,
                               const QSelection& selection) {
  validate(s);
  const int obs_dim = std::max(split.train.obs_dim(), 1);
  const int num_actions = std::max(split.train.num_actions, 1);
  Pcg64 nu_rng(seed + kValueDiceNuSeedOffset);
  nn::Network<float> nu(valuedice_nu_architecture(s, obs_dim, num_actions), nu_rng);
  nn::Adam<float> nu_adam(s.nu_adam, nu.num_params());
  ValueDiceObjective<float> objective(s);
  nn::GradientPenalty<float> penalty(s.penalty_step);
  Pcg64 penalty_rng(seed + kValueDicePenaltySeedOffset);
  RowMatrixF interpolates;
  const Eigen::Index d = obs_dim, A = num_actions;
  // ν descends J + penalty inside the loss (its Adam steps right after its gradient); the policy
  // ascends J in the shared loop. The loop's loss is J alone, so the reported numbers are J.
  const QLoss loss = [&](nn::Network<float>& net, const QBatch& b, const nn::Network<float>*,
                         bool grads) {
    if (grads) nu.zero_grad();
    const double j =
        objective.evaluate(net, nu, b.x, b.actions, b.next, b.not_done, b.starts, grads).total;
    if (!grads || !std::isfinite(j)) return j;
    if (s.nu_gradient_penalty > 0) {
      // Row r: u·(s_r, a_r) + (1 − u)·(s_p, e_k), p another uniform draw from the batch and k a
      // uniform action; below it u·(s′_r, π(·|s′_r)) + (1 − u)·(s′_p, π(·|s′_p)).
      const Eigen::MatrixXd& pi = objective.policy_probabilities();
      const Eigen::Index B = b.x.rows();
      interpolates.setZero(2 * B, d + A);
      for (Eigen::Index r = 0; r < B; ++r) {
        const auto p = static_cast<Eigen::Index>(penalty_rng.below(static_cast<uint64_t>(B)));
        const auto k = static_cast<Eigen::Index>(penalty_rng.below(static_cast<uint64_t>(A)));
        const auto u = static_cast<float>(penalty_rng.uniform());
        interpolates.row(r).head(d) = u * b.x.row(r) + (1 - u) * b.x.row(p);
        interpolates(r, d + b.actions[static_cast<std::size_t>(r)]) += u;
        interpolates(r, d + k) += 1 - u;
        interpolates.row(B + r).head(d) = u * b.next.row(r) + (1 - u) * b.next.row(p);
        interpolates.row(B + r).tail(A) = (u * pi.row(r) + (1 - u) * pi.row(p)).cast<float>();
      }
      penalty.evaluate(nu, 0, interpolates, s.nu_gradient_penalty, true);
    }
    nu_adam.step(nu.params(), nu.grads());
    return j;
  };
  TrainedQNetwork trained = train_q_network(split, valuedice_spec(s),
                                            valuedice_policy_architecture(s, obs_dim, num_actions),
                                            loss, seed, progress, selection);
  ValueDiceModel m = q_model_from<ValueDiceModel>(std::move(trained), s, split);
  m.nu = std::move(nu);
  return m;
}

RowMatrixF ValueDiceModel::logits(const RowMatrixF& obs) const {
  return network.predict(0, normalised_observations(normalizer, obs, obs_dim, "valuedice model"));
}

RowMatrixF ValueDiceModel::nu_values(const RowMatrixF& obs) const {
  RowMatrixF in;
  nu_inputs<float>(normalised_observations(normalizer, obs, obs_dim, "valuedice model"),
                   num_actions, in);
  const RowMatrixF v = nu.predict(0, in);
  return v.reshaped<Eigen::RowMajor>(obs.rows(), num_actions);
}

std::shared_ptr<rl::QPolicy> ValueDiceModel::greedy_policy() const {
  return std::make_shared<rl::QPolicy>(network, normalizer);
}

void save_valuedice(const std::filesystem::path& policy_path, const std::filesystem::path& nu_path,
                    const ValueDiceModel& model) {
  // ν first: a run directory whose policy file exists has its ν too. ν's input is the state then
  // the one-hot action; the file's normalizer is the state's, extended by mean 0 and std 1 so that
  // the file applies to [s | one-hot a] as it stands.
  nn::Normalizer extended = model.normalizer;
  const Eigen::Index d = model.normalizer.mean.size();
  extended.mean.conservativeResize(d + model.num_actions);
  extended.std.conservativeResize(d + model.num_actions);
  extended.mean.tail(model.num_actions).setZero();
  extended.std.tail(model.num_actions).setOnes();
  nn::save_model(
      nu_path, model.nu,
      nn::ModelExtras{extended,
                      json{{"kind", "valuedice_nu"}, {"input", "state|one-hot action"}}.dump()});
  save_q_model(policy_path, model, "valuedice");
}

ValueDiceModel load_valuedice(const std::filesystem::path& policy_path,
                              const std::filesystem::path& nu_path) {
  ValueDiceModel m = load_q_model<ValueDiceModel>(policy_path, "valuedice");
  nn::LoadedModel<float> nu = nn::load_model<float>(nu_path);
  json meta;
  try {
    meta = json::parse(nu.extras.metadata);
  } catch (const json::exception&) {
    fail("{}: metadata: not JSON", nu_path.string());
  }
  require(meta.is_object() && meta.value("kind", "") == "valuedice_nu",
          "{}: metadata: kind: not \"valuedice_nu\"", nu_path.string());
  const nn::Architecture& arch = nu.network.architecture();
  require(arch.parts.size() == 1 && arch.parts[0].name == "nu" &&
              arch.input_dim == m.obs_dim + m.num_actions && nu.network.output_dim(0) == 1,
          "{}: architecture: not {}'s ν ({} + {} inputs, 1 output)", nu_path.string(),
          policy_path.string(), m.obs_dim, m.num_actions);
  const Eigen::Index d = m.normalizer.mean.size();
  require(nu.extras.normalizer.has_value() &&
              nu.extras.normalizer->mean.head(d) == m.normalizer.mean &&
              nu.extras.normalizer->std.head(d) == m.normalizer.std,
          "{}: normalizer: not {}'s", nu_path.string(), policy_path.string());
  m.nu = std::move(nu.network);
  return m;
}

}  // namespace batchirl::il
