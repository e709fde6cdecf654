#include "batchirl/il/avril.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl::il {
using nlohmann::json;

namespace {
QTrainingSpec avril_spec(const AvrilSettings& s) {
  return QTrainingSpec{.who = "avril",
                       .hidden = s.hidden,
                       .adam = s.adam,
                       .batch_size = s.batch_size,
                       .steps = s.steps,
                       .eval_every = s.eval_every,
                       .normalize = s.normalize,
                       .normalizer_clip = s.normalizer_clip};
}

}  // namespace

void validate(const AvrilSettings& s) {
  for (const auto* layers : {&s.hidden, &s.encoder_hidden}) {
    const char* key = layers == &s.hidden ? "hidden" : "encoder_hidden";
    require(!layers->empty(), "{}: needs at least one layer", key);
    for (int h : *layers) require(h > 0, "{}: widths must be > 0, got {}", key, h);
  }
  require(std::isfinite(s.lambda) && s.lambda >= 0, "lambda: must be >= 0, got {}", s.lambda);
  require(std::isfinite(s.gamma) && s.gamma >= 0 && s.gamma < 1, "gamma: must be in [0, 1), got {}",
          s.gamma);
  validate(avril_spec(s));
}

nn::Architecture avril_q_architecture(const AvrilSettings& s, int obs_dim, int num_actions) {
  return elu_q_architecture(s.hidden, obs_dim, num_actions, "avril q network");
}

nn::Architecture avril_encoder_architecture(const AvrilSettings& s, int obs_dim, int num_actions) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  const int out = s.state_only ? 2 : 2 * num_actions;  // means, then log standard deviations
  arch.parts.push_back(nn::mlp_part("reward", s.encoder_hidden, out, nn::Activation::kElu, 1.0));
  arch.validate("avril reward encoder");
  return arch;
}

template <typename T>
typename AvrilObjective<T>::Terms AvrilObjective<T>::evaluate(
    nn::Network<T>& q_net, nn::Network<T>& encoder, const nn::ConstMatrixRef<T>& x,
    std::span<const int> actions, const nn::ConstMatrixRef<T>& next, std::span<const T> not_done,
    bool grads) {
  const Eigen::Index B = x.rows();
  require(B > 0 && next.rows() == B && static_cast<Eigen::Index>(actions.size()) == B &&
              static_cast<Eigen::Index>(not_done.size()) == B,
          "avril objective: batch sizes disagree");
  input_.resize(2 * B, x.cols());
  input_.topRows(B) = x;
  input_.bottomRows(B) = next;
  const nn::RowMatrix<T>& q = q_net.forward(0, input_);
  const nn::RowMatrix<T>& e = encoder.forward(0, x);
  const Eigen::Index A = q.cols();
  const double lambda = s_.lambda, gamma = s_.gamma, inv_b = 1.0 / static_cast<double>(B);
  const double half_log_2pi = 0.5 * std::log(2 * std::numbers::pi);
  Terms t;
  d_q_.setZero(2 * B, A);
  d_e_.setZero(B, e.cols());
  std::vector<double> p(static_cast<std::size_t>(A)), pn(static_cast<std::size_t>(A));
  // softmax of row r of q into out; returns log Σ exp (shifted by the row max).
  auto softmax = [&](Eigen::Index r, std::vector<double>& out) {
    const double m = static_cast<double>(q.row(r).maxCoeff());
    double sum = 0;
    for (Eigen::Index c = 0; c < A; ++c) sum += out[c] = std::exp(static_cast<double>(q(r, c)) - m);
    for (double& v : out) v /= sum;
    return m + std::log(sum);
  };
  for (Eigen::Index b = 0; b < B; ++b) {
    const int a = actions[static_cast<std::size_t>(b)];
    require(a >= 0 && a < A, "avril objective: action {} out of range", a);
    const double q_sa = static_cast<double>(q(b, a));
    t.nll += (softmax(b, p) - q_sa) * inv_b;
    // Q(s′, a′) as the expectation under the model's own policy softmax(Q(s′,·)).
    softmax(B + b, pn);
    double v_next = 0;
    for (Eigen::Index c = 0; c < A; ++c) v_next += pn[c] * static_cast<double>(q(B + b, c));
    const double nd = static_cast<double>(not_done[static_cast<std::size_t>(b)]);
    const double td = q_sa - nd * gamma * v_next;
    const Eigen::Index mu_col = s_.state_only ? 0 : a;
    const Eigen::Index log_sd_col = s_.state_only ? 1 : A + a;
    const double mu = static_cast<double>(e(b, mu_col));
    const double log_sd = static_cast<double>(e(b, log_sd_col));
    const double var = std::exp(2 * log_sd), z = td - mu;
    t.td_nll += (log_sd + half_log_2pi + 0.5 * z * z / var) * inv_b;
    t.kl += 0.5 * (-2 * log_sd - 1 + var + mu * mu) * inv_b;
    if (!grads) continue;
    for (Eigen::Index c = 0; c < A; ++c) d_q_(b, c) += static_cast<T>(p[c] * inv_b);
    d_q_(b, a) -= static_cast<T>(inv_b);
    const double d_td = lambda * z / var * inv_b;
    d_q_(b, a) += static_cast<T>(d_td);
    // d v′ / d Q(s′, c) = π′_c·(1 + Q(s′, c) − v′).
    for (Eigen::Index c = 0; c < A; ++c)
      d_q_(B + b, c) += static_cast<T>(-d_td * nd * gamma * pn[c] *
                                       (1 + static_cast<double>(q(B + b, c)) - v_next));
    d_e_(b, mu_col) += static_cast<T>((-lambda * z / var + mu) * inv_b);
    d_e_(b, log_sd_col) += static_cast<T>((lambda * (1 - z * z / var) + var - 1) * inv_b);
  }
  t.total = t.nll + t.kl + lambda * t.td_nll;
  if (grads) {
    q_net.backward(0, d_q_);
    encoder.backward(0, d_e_);
  }
  return t;
}

template class AvrilObjective<float>;
template class AvrilObjective<double>;

AvrilModel train_avril(const Split& split, const AvrilSettings& s, uint64_t seed,
                       const std::function<void(const QTrainingHistory&)>& progress,
                       const QSelection& selection) {
  validate(s);
  const QTrainingSpec spec = avril_spec(s);
  const int obs_dim = std::max(split.train.obs_dim(), 1);
  const int num_actions = std::max(split.train.num_actions, 1);
  Pcg64 encoder_rng(seed + kAvrilEncoderSeedOffset);
  nn::Network<float> encoder(avril_encoder_architecture(s, obs_dim, num_actions), encoder_rng);
  nn::Adam<float> encoder_adam(s.adam, encoder.num_params());
  AvrilObjective<float> objective(s);
  // The encoder is trained inside the loss: its Adam steps right after its gradient, the
  // Q-network's in the shared loop right after; Adam is per parameter, so the two are one joint
  // step. Validation calls (grads = false) leave it alone.
  const QLoss loss = [&](nn::Network<float>& net, const QBatch& b, const nn::Network<float>*,
                         bool grads) {
    if (grads) encoder.zero_grad();
    const double total =
        objective.evaluate(net, encoder, b.x, b.actions, b.next, b.not_done, grads).total;
    if (grads && std::isfinite(total)) encoder_adam.step(encoder.params(), encoder.grads());
    return total;
  };
  TrainedQNetwork trained = train_q_network(
      split, spec, avril_q_architecture(s, obs_dim, num_actions), loss, seed, progress, selection);
  AvrilModel m = q_model_from<AvrilModel>(std::move(trained), s, split);
  m.encoder = std::move(encoder);
  return m;
}

RowMatrixF AvrilModel::q_values(const RowMatrixF& obs) const {
  return network.predict(0, normalised_observations(normalizer, obs, obs_dim, "avril model"));
}

std::vector<double> AvrilModel::reward_means(const RowMatrixF& obs,
                                             std::span<const int32_t> actions) const {
  require(actions.size() == static_cast<std::size_t>(obs.rows()),
          "avril rewards: {} observations, {} actions", obs.rows(), actions.size());
  const RowMatrixF e =
      encoder.predict(0, normalised_observations(normalizer, obs, obs_dim, "avril model"));
  std::vector<double> r(actions.size());
  for (std::size_t i = 0; i < r.size(); ++i) {
    require(actions[i] >= 0 && actions[i] < num_actions, "avril rewards: action {} out of range",
            actions[i]);
    r[i] =
        static_cast<double>(e(static_cast<Eigen::Index>(i), settings.state_only ? 0 : actions[i]));
  }
  return r;
}

std::shared_ptr<rl::QPolicy> AvrilModel::greedy_policy() const {
  return std::make_shared<rl::QPolicy>(network, normalizer);
}

void save_avril(const std::filesystem::path& q_path, const std::filesystem::path& encoder_path,
                const AvrilModel& model) {
  // The encoder first: a run directory whose Q-network file exists has its encoder too.
  nn::save_model(encoder_path, model.encoder,
                 nn::ModelExtras{model.normalizer, json{{"kind", "avril_reward"}}.dump()});
  save_q_model(q_path, model, "avril");
}

AvrilModel load_avril(const std::filesystem::path& q_path,
                      const std::filesystem::path& encoder_path) {
  AvrilModel m = load_q_model<AvrilModel>(q_path, "avril");
  nn::LoadedModel<float> enc = nn::load_model<float>(encoder_path);
  const nn::Architecture& arch = enc.network.architecture();
  const int out = m.settings.state_only ? 2 : 2 * m.num_actions;
  require(arch.parts.size() == 1 && arch.parts[0].name == "reward" && arch.input_dim == m.obs_dim &&
              enc.network.output_dim(0) == out,
          "{}: architecture: not {}'s reward encoder ({} inputs, {} outputs)",
          encoder_path.string(), q_path.string(), m.obs_dim, out);
  m.encoder = std::move(enc.network);
  return m;
}

}  // namespace batchirl::il
