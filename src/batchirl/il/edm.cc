#include "batchirl/il/edm.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "batchirl/core/error.h"

namespace batchirl::il {

namespace {
QTrainingSpec edm_spec(const EdmSettings& s) {
  return QTrainingSpec{.who = "edm",
                       .hidden = s.hidden,
                       .adam = s.adam,
                       .batch_size = s.batch_size,
                       .steps = s.steps,
                       .eval_every = s.eval_every,
                       .normalize = s.normalize,
                       .normalizer_clip = s.normalizer_clip,
                       .needs_next = false};
}

// Row-wise log-sum-exp and softmax of logits, in double.
template <typename T>
void edm_softmax_rows(const nn::RowMatrix<T>& logits, Eigen::Index first, Eigen::Index rows,
                      Eigen::VectorXd& lse, Eigen::MatrixXd& p) {
  lse.resize(rows);
  p.resize(rows, logits.cols());
  for (Eigen::Index r = 0; r < rows; ++r) {
    const Eigen::RowVectorXd z = logits.row(first + r).template cast<double>();
    const double m = z.maxCoeff();
    p.row(r) = (z.array() - m).exp().matrix();
    const double sum = p.row(r).sum();
    p.row(r) /= sum;
    lse[r] = m + std::log(sum);
  }
}
}  // namespace

void validate(const EdmSettings& s) {
  require(std::isfinite(s.occupancy_weight) && s.occupancy_weight >= 0,
          "occupancy_weight: must be >= 0, got {}", s.occupancy_weight);
  require(s.sgld_buffer_size > 0, "sgld_buffer_size: must be > 0, got {}", s.sgld_buffer_size);
  require(std::isfinite(s.sgld_step) && s.sgld_step > 0, "sgld_step: must be > 0, got {}",
          s.sgld_step);
  require(std::isfinite(s.sgld_noise) && s.sgld_noise >= 0, "sgld_noise: must be >= 0, got {}",
          s.sgld_noise);
  require(s.sgld_steps > 0, "sgld_steps: must be > 0, got {}", s.sgld_steps);
  require(std::isfinite(s.sgld_reinit) && s.sgld_reinit >= 0 && s.sgld_reinit <= 1,
          "sgld_reinit: must be in [0, 1], got {}", s.sgld_reinit);
  require(std::isfinite(s.sgld_init_low) && std::isfinite(s.sgld_init_high) &&
              s.sgld_init_low < s.sgld_init_high,
          "sgld_init_low: must be below sgld_init_high, got {} and {}", s.sgld_init_low,
          s.sgld_init_high);
  validate(edm_spec(s));
}

nn::Architecture edm_architecture(const EdmSettings& s, int obs_dim, int num_actions) {
  return elu_q_architecture(s.hidden, obs_dim, num_actions, "edm network");
}

template <typename T>
typename EdmObjective<T>::Terms EdmObjective<T>::evaluate(nn::Network<T>& net,
                                                          const nn::ConstMatrixRef<T>& x,
                                                          std::span<const int> actions,
                                                          const nn::ConstMatrixRef<T>& samples,
                                                          bool grads) {
  const Eigen::Index B = x.rows(), Q = samples.rows();
  require(B > 0 && static_cast<Eigen::Index>(actions.size()) == B &&
              (Q == 0 || samples.cols() == x.cols()),
          "edm objective: batch sizes disagree");
  // One forward over [s; s̃] so that one backward carries both terms.
  input_.resize(B + Q, x.cols());
  input_.topRows(B) = x;
  if (Q > 0) input_.bottomRows(Q) = samples;
  const nn::RowMatrix<T>& f = net.forward(0, input_);
  const Eigen::Index A = f.cols();
  Eigen::VectorXd lse_p, lse_q;
  Eigen::MatrixXd p_p, p_q;
  edm_softmax_rows(f, 0, B, lse_p, p_p);
  edm_softmax_rows(f, B, Q, lse_q, p_q);
  Terms t;
  for (Eigen::Index b = 0; b < B; ++b) {
    const int a = actions[static_cast<std::size_t>(b)];
    require(a >= 0 && a < A, "edm objective: action {} out of range", a);
    t.cross_entropy += lse_p[b] - static_cast<double>(f(b, a));
  }
  t.cross_entropy /= static_cast<double>(B);
  const bool contrast = Q > 0 && s_.occupancy_weight > 0;
  if (contrast) t.delta = lse_q.mean() - lse_p.mean();
  t.total = t.cross_entropy + (contrast ? s_.occupancy_weight * (t.delta + t.delta * t.delta) : 0);
  if (!grads) return t;
  // dL/dδ = w·(1 + 2δ); dδ/dLSE = ±1/n; dLSE/df = softmax; dCE/df = (softmax − e_a)/B.
  const double g = contrast ? s_.occupancy_weight * (1 + 2 * t.delta) : 0.0;
  d_logits_.resize(B + Q, A);
  for (Eigen::Index b = 0; b < B; ++b)
    for (Eigen::Index c = 0; c < A; ++c)
      d_logits_(b, c) =
          static_cast<T>((p_p(b, c) - (c == actions[static_cast<std::size_t>(b)] ? 1.0 : 0.0)) /
                             static_cast<double>(B) -
                         g * p_p(b, c) / static_cast<double>(B));
  for (Eigen::Index r = 0; r < Q; ++r)
    for (Eigen::Index c = 0; c < A; ++c)
      d_logits_(B + r, c) = static_cast<T>(g * p_q(r, c) / static_cast<double>(Q));
  net.backward(0, d_logits_);
  return t;
}

template class EdmObjective<float>;
template class EdmObjective<double>;

EdmSampler::EdmSampler(const EdmSettings& s, int obs_dim, uint64_t seed)
    : s_(s), rng_(seed), buffer_(s.sgld_buffer_size, obs_dim) {
  for (Eigen::Index r = 0; r < buffer_.rows(); ++r) uniform_row(r, buffer_);
}

void EdmSampler::uniform_row(Eigen::Index r, RowMatrixF& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    m(r, c) = static_cast<float>(rng_.uniform(s_.sgld_init_low, s_.sgld_init_high));
}

const RowMatrixF& EdmSampler::sample(nn::Network<float>& net, int batch) {
  const Eigen::Index B = batch, d = buffer_.cols();
  x_.resize(B, d);
  rows_.resize(static_cast<std::size_t>(B));
  for (Eigen::Index b = 0; b < B; ++b) {
    const auto r = static_cast<Eigen::Index>(rng_.below(static_cast<uint64_t>(buffer_.rows())));
    rows_[static_cast<std::size_t>(b)] = r;
    if (rng_.uniform() < s_.sgld_reinit)
      uniform_row(b, x_);
    else
      x_.row(b) = buffer_.row(r);
  }
  Eigen::VectorXd lse;
  Eigen::MatrixXd p;
  for (int k = 0; k < s_.sgld_steps; ++k) {
    // ∇_s Σ_b LSE f(s_b): back-propagate each row's softmax to the input.
    const RowMatrixF& f = net.forward(0, x_);
    edm_softmax_rows(f, 0, B, lse, p);
    d_out_ = p.cast<float>();
    const RowMatrixF& grad = net.backward(0, d_out_);
    for (Eigen::Index b = 0; b < B; ++b)
      for (Eigen::Index c = 0; c < d; ++c)
        x_(b, c) += static_cast<float>(s_.sgld_step * static_cast<double>(grad(b, c)) +
                                       s_.sgld_noise * rng_.normal());
  }
  for (Eigen::Index b = 0; b < B; ++b) buffer_.row(rows_[static_cast<std::size_t>(b)]) = x_.row(b);
  return x_;
}

EdmModel train_edm(const Split& split, const EdmSettings& s, uint64_t seed,
                   const std::function<void(const QTrainingHistory&)>& progress,
                   const QSelection& selection) {
  validate(s);
  const int obs_dim = std::max(split.train.obs_dim(), 1);
  const int num_actions = std::max(split.train.num_actions, 1);
  EdmSampler sampler(s, obs_dim, seed + kEdmSgldSeedOffset);
  EdmObjective<float> objective(s);
  const RowMatrixF no_samples(0, obs_dim);
  const QLoss loss = [&](nn::Network<float>& net, const QBatch& b, const nn::Network<float>*,
                         bool grads) {
    if (!grads) return objective.evaluate(net, b.x, b.actions, no_samples, false).total;
    const RowMatrixF& samples =
        s.occupancy_weight > 0 ? sampler.sample(net, static_cast<int>(b.x.rows())) : no_samples;
    net.zero_grad();  // SGLD's backward passes left parameter gradients behind
    return objective.evaluate(net, b.x, b.actions, samples, true).total;
  };
  return q_model_from<EdmModel>(
      train_q_network(split, edm_spec(s), edm_architecture(s, obs_dim, num_actions), loss, seed,
                      progress, selection),
      s, split);
}

RowMatrixF EdmModel::logits(const RowMatrixF& obs) const {
  return network.predict(0, normalised_observations(normalizer, obs, obs_dim, "edm model"));
}

std::vector<double> EdmModel::log_occupancy(const RowMatrixF& obs) const {
  const RowMatrixF f = logits(obs);
  Eigen::VectorXd lse;
  Eigen::MatrixXd p;
  edm_softmax_rows(f, 0, f.rows(), lse, p);
  return std::vector<double>(lse.begin(), lse.end());
}

std::shared_ptr<rl::QPolicy> EdmModel::greedy_policy() const {
  return std::make_shared<rl::QPolicy>(network, normalizer);
}

void save_edm(const std::filesystem::path& path, const EdmModel& model) {
  save_q_model(path, model, "edm");
}

EdmModel load_edm(const std::filesystem::path& path) { return load_q_model<EdmModel>(path, "edm"); }

}  // namespace batchirl::il
