#include "batchirl/il/iq_learn.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/core/rng.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/nn/gradient_penalty.h"
#include "batchirl/nn/losses.h"

namespace batchirl::il {
using nlohmann::json;

namespace {
QTrainingSpec iq_learn_spec(const IqLearnSettings& s) {
  return QTrainingSpec{.who = "iq-learn",
                       .hidden = s.hidden,
                       .adam = s.adam,
                       .batch_size = s.batch_size,
                       .steps = s.steps,
                       .eval_every = s.eval_every,
                       .normalize = s.normalize,
                       .normalizer_clip = s.normalizer_clip,
                       .target_update_every = s.target_update_every,
                       .needs_starts = s.value_loss == IqValueLoss::kV0};
}

}  // namespace

void validate(const IqLearnSettings& s) {
  require(std::isfinite(s.temperature) && s.temperature > 0, "temperature: must be > 0, got {}",
          s.temperature);
  require(std::isfinite(s.gamma) && s.gamma >= 0 && s.gamma < 1, "gamma: must be in [0, 1), got {}",
          s.gamma);
  require(std::isfinite(s.chi2_alpha) && s.chi2_alpha > 0, "chi2_alpha: must be > 0, got {}",
          s.chi2_alpha);
  require(std::isfinite(s.gradient_penalty) && s.gradient_penalty >= 0,
          "gradient_penalty: must be >= 0, got {}", s.gradient_penalty);
  require(std::isfinite(s.penalty_step) && s.penalty_step > 0, "penalty_step: must be > 0, got {}",
          s.penalty_step);
  validate(iq_learn_spec(s));
}

nn::Architecture iq_learn_architecture(const IqLearnSettings& s, int obs_dim, int num_actions) {
  return elu_q_architecture(s.hidden, obs_dim, num_actions, "iq-learn q network");
}

namespace {

// V = α·log Σ exp(Q/α) of each row, and π = softmax(Q/α) into probs; shifted by the row max so
// that a small α (0.001: Q/α of order 1e5) never overflows.
template <typename T>
void soft_values(const nn::ConstMatrixRef<T>& q, double alpha, std::vector<double>& v,
                 nn::RowMatrix<T>& probs) {
  v.resize(static_cast<std::size_t>(q.rows()));
  probs.resize(q.rows(), q.cols());
  for (Eigen::Index b = 0; b < q.rows(); ++b) {
    const double m = static_cast<double>(q.row(b).maxCoeff());
    double sum = 0;
    for (Eigen::Index a = 0; a < q.cols(); ++a) {
      const double e = std::exp((static_cast<double>(q(b, a)) - m) / alpha);
      probs(b, a) = static_cast<T>(e);
      sum += e;
    }
    probs.row(b) /= static_cast<T>(sum);
    v[static_cast<std::size_t>(b)] = m + alpha * std::log(sum);
  }
}

}  // namespace

template <typename T>
typename IqObjective<T>::Terms IqObjective<T>::evaluate(
    nn::Network<T>& net, const nn::ConstMatrixRef<T>& x, std::span<const int> actions,
    const nn::ConstMatrixRef<T>& next, std::span<const T> not_done,
    const nn::ConstMatrixRef<T>& starts, const nn::Network<T>* target, bool grads) {
  const Eigen::Index B = x.rows();
  require(B > 0 && next.rows() == B && static_cast<Eigen::Index>(actions.size()) == B &&
              static_cast<Eigen::Index>(not_done.size()) == B,
          "iq-learn objective: batch sizes disagree");
  const bool v0 = s_.value_loss == IqValueLoss::kV0;
  const Eigen::Index S = v0 ? starts.rows() : 0;
  require(!v0 || S > 0, "iq-learn objective: value_loss v0 needs episode starts");
  // One forward over [x; s′ (online V(s′) only); s0 (v0 only)], so one backward serves all.
  const Eigen::Index N = B * (target ? 1 : 2) + S;
  input_.resize(N, x.cols());
  input_.topRows(B) = x;
  if (!target) input_.middleRows(B, B) = next;
  if (S > 0) input_.bottomRows(S) = starts;
  const nn::RowMatrix<T>& q = net.forward(0, input_);
  std::vector<double> v;
  soft_values<T>(q, s_.temperature, v, probs_);
  std::vector<double> v_next(static_cast<std::size_t>(B));
  nn::RowMatrix<T> target_probs;
  if (target) {
    target_q_ = target->predict(0, next);
    soft_values<T>(target_q_, s_.temperature, v_next, target_probs);
  } else {
    for (Eigen::Index b = 0; b < B; ++b)
      v_next[static_cast<std::size_t>(b)] = v[static_cast<std::size_t>(B + b)];
  }
  const bool chi2 = s_.divergence == IqDivergence::kChi2;
  const double c = 1.0 / (4.0 * s_.chi2_alpha), gamma = s_.gamma;
  Terms t;
  d_q_.setZero(N, q.cols());
  for (Eigen::Index b = 0; b < B; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const int a = actions[i];
    require(a >= 0 && a < q.cols(), "iq-learn objective: action {} out of range", a);
    const double y = static_cast<double>(not_done[i]) * gamma * v_next[i];
    const double r = static_cast<double>(q(b, a)) - y;
    t.mean_reward += r / B;
    t.softq -= r / B;
    if (!v0) t.value += (v[i] - y) / B;
    if (chi2) t.chi2 += c * r * r / B;
    if (!grads) continue;
    // dL/dr, dL/dy and dL/dV(s) of this transition; V′(Q) = π.
    const double d_r = (-1.0 + (chi2 ? 2.0 * c * r : 0.0)) / B;
    const double d_y = -d_r - (v0 ? 0.0 : 1.0 / B);
    d_q_(b, a) += static_cast<T>(d_r);
    if (!v0) d_q_.row(b) += static_cast<T>(1.0 / B) * probs_.row(b);
    if (!target)
      d_q_.row(B + b) +=
          static_cast<T>(static_cast<double>(not_done[i]) * gamma * d_y) * probs_.row(B + b);
  }
  if (v0) {
    double mean_v0 = 0;
    for (Eigen::Index j = 0; j < S; ++j) mean_v0 += v[static_cast<std::size_t>(N - S + j)] / S;
    t.value = (1.0 - gamma) * mean_v0;
    if (grads)
      for (Eigen::Index j = 0; j < S; ++j)
        d_q_.row(N - S + j) += static_cast<T>((1.0 - gamma) / S) * probs_.row(N - S + j);
  }
  t.total = t.softq + t.value + t.chi2;
  if (grads) net.backward(0, d_q_);
  return t;
}

template class IqObjective<float>;
template class IqObjective<double>;

IqLearnModel train_iq_learn(const Split& split, const IqLearnSettings& s, uint64_t seed,
                            const IqProgress& progress, const QSelection& selection) {
  validate(s);
  const QTrainingSpec spec = iq_learn_spec(s);
  IqObjective<float> objective(s);
  nn::GradientPenalty<float> penalty(s.penalty_step);
  Pcg64 penalty_rng(seed + kIqLearnPenaltySeedOffset);
  RowMatrixF interpolates;
  // The loop's loss is the objective alone; the penalty only adds its gradient.
  const QLoss loss = [&](nn::Network<float>& net, const QBatch& b, const nn::Network<float>* target,
                         bool grads) {
    const double l =
        objective.evaluate(net, b.x, b.actions, b.next, b.not_done, b.starts, target, grads).total;
    if (grads && s.gradient_penalty > 0) {
      const Eigen::Index B = b.x.rows();
      interpolates.resize(B, b.x.cols());
      for (Eigen::Index r = 0; r < B; ++r) {
        const auto p = static_cast<Eigen::Index>(penalty_rng.below(static_cast<uint64_t>(B)));
        const auto u = static_cast<float>(penalty_rng.uniform());
        interpolates.row(r) = u * b.x.row(r) + (1 - u) * b.x.row(p);
      }
      penalty.evaluate(net, 0, interpolates, s.gradient_penalty, true);
    }
    return l;
  };
  const int obs_dim = split.train.obs_dim(), num_actions = split.train.num_actions;
  return q_model_from<IqLearnModel>(
      train_q_network(split, spec,
                      iq_learn_architecture(s, std::max(obs_dim, 1), std::max(num_actions, 1)),
                      loss, seed, progress, selection),
      s, split);
}

RowMatrixF IqLearnModel::q_values(const RowMatrixF& obs) const {
  return network.predict(0, normalised_observations(normalizer, obs, obs_dim, "iq-learn model"));
}

Eigen::VectorXd IqLearnModel::values(const RowMatrixF& obs) const {
  const RowMatrixF q = q_values(obs);
  std::vector<double> v;
  RowMatrixF probs;
  soft_values<float>(q, settings.temperature, v, probs);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

RowMatrixF IqLearnModel::policy_probabilities(const RowMatrixF& obs) const {
  const RowMatrixF q = q_values(obs);
  std::vector<double> v;
  RowMatrixF probs;
  soft_values<float>(q, settings.temperature, v, probs);
  return probs;
}

std::vector<double> IqLearnModel::rewards(const RowMatrixF& obs, std::span<const int32_t> actions,
                                          const RowMatrixF& next_obs,
                                          std::span<const uint8_t> terminated) const {
  const auto n = static_cast<std::size_t>(obs.rows());
  require(actions.size() == n && terminated.size() == n && next_obs.rows() == obs.rows(),
          "iq-learn rewards: {} observations, {} actions, {} next observations, {} flags", n,
          actions.size(), next_obs.rows(), terminated.size());
  const RowMatrixF q = q_values(obs);
  const Eigen::VectorXd v_next = values(next_obs);
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    require(actions[i] >= 0 && actions[i] < num_actions, "iq-learn rewards: action {} out of range",
            actions[i]);
    const auto b = static_cast<Eigen::Index>(i);
    r[i] =
        static_cast<double>(q(b, actions[i])) - (terminated[i] ? 0.0 : settings.gamma * v_next[b]);
  }
  return r;
}

std::vector<double> IqLearnModel::rewards(const Dataset& d) const {
  return rewards(d.observations, d.actions, d.next_observations, d.terminated);
}

std::shared_ptr<rl::QPolicy> IqLearnModel::greedy_policy() const {
  return std::make_shared<rl::QPolicy>(network, normalizer);
}

void save_iq_learn(const std::filesystem::path& path, const IqLearnModel& model) {
  save_q_model(path, model, "iq_learn");
}

IqLearnModel load_iq_learn(const std::filesystem::path& path) {
  return load_q_model<IqLearnModel>(path, "iq_learn");
}

}  // namespace batchirl::il
