#include "batchirl/il/rcal.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "batchirl/core/error.h"

namespace batchirl::il {
using nlohmann::json;

namespace {
QTrainingSpec rcal_spec(const RcalSettings& s) {
  return QTrainingSpec{.who = "rcal",
                       .hidden = s.hidden,
                       .adam = s.adam,
                       .batch_size = s.batch_size,
                       .steps = s.steps,
                       .eval_every = s.eval_every,
                       .normalize = s.normalize,
                       .normalizer_clip = s.normalizer_clip};
}

}  // namespace

void validate(const RcalSettings& s) {
  require(std::isfinite(s.margin) && s.margin >= 0, "margin: must be >= 0, got {}", s.margin);
  require(std::isfinite(s.lambda) && s.lambda >= 0, "lambda: must be >= 0, got {}", s.lambda);
  require(std::isfinite(s.gamma) && s.gamma >= 0 && s.gamma < 1, "gamma: must be in [0, 1), got {}",
          s.gamma);
  validate(rcal_spec(s));
}

nn::Architecture rcal_architecture(const RcalSettings& s, int obs_dim, int num_actions) {
  return elu_q_architecture(s.hidden, obs_dim, num_actions, "rcal score network");
}

template <typename T>
typename RcalObjective<T>::Terms RcalObjective<T>::evaluate(
    nn::Network<T>& net, const nn::ConstMatrixRef<T>& x, std::span<const int> actions,
    const nn::ConstMatrixRef<T>& next, std::span<const T> not_done, bool grads) {
  const Eigen::Index B = x.rows();
  require(B > 0 && next.rows() == B && static_cast<Eigen::Index>(actions.size()) == B &&
              static_cast<Eigen::Index>(not_done.size()) == B,
          "rcal objective: batch sizes disagree");
  // One forward over [s; s′] so that one backward carries both terms' gradients.
  input_.resize(2 * B, x.cols());
  input_.topRows(B) = x;
  input_.bottomRows(B) = next;
  const nn::RowMatrix<T>& q = net.forward(0, input_);
  const Eigen::Index A = q.cols();
  Terms t;
  d_q_.setZero(2 * B, A);
  for (Eigen::Index b = 0; b < B; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const int a = actions[i];
    require(a >= 0 && a < A, "rcal objective: action {} out of range", a);
    // Large-margin term: max_c (Q(s,c) + l(a,c)) − Q(s,a), first maximiser on ties.
    Eigen::Index best = 0;
    double best_score = -INFINITY;
    for (Eigen::Index c = 0; c < A; ++c) {
      const double score = static_cast<double>(q(b, c)) + (c == a ? 0.0 : s_.margin);
      if (score > best_score) best_score = score, best = c;
    }
    t.margin += (best_score - static_cast<double>(q(b, a))) / B;
    // Reward term: |Q(s,a) − (1 − d)·γ·max_c Q(s′,c)|.
    Eigen::Index next_best = 0;
    q.row(B + b).maxCoeff(&next_best);
    const double nd = static_cast<double>(not_done[i]);
    const double reward =
        static_cast<double>(q(b, a)) - nd * s_.gamma * static_cast<double>(q(B + b, next_best));
    t.reward_l1 += std::abs(reward) / B;
    if (!grads) continue;
    d_q_(b, best) += static_cast<T>(1.0 / B);
    d_q_(b, a) -= static_cast<T>(1.0 / B);
    const double sign = reward > 0 ? 1.0 : (reward < 0 ? -1.0 : 0.0);
    d_q_(b, a) += static_cast<T>(s_.lambda * sign / B);
    d_q_(B + b, next_best) -= static_cast<T>(s_.lambda * sign * nd * s_.gamma / B);
  }
  t.total = t.margin + s_.lambda * t.reward_l1;
  if (grads) net.backward(0, d_q_);
  return t;
}

template class RcalObjective<float>;
template class RcalObjective<double>;

RcalModel train_rcal(const Split& split, const RcalSettings& s, uint64_t seed,
                     const std::function<void(const QTrainingHistory&)>& progress,
                     const QSelection& selection) {
  validate(s);
  const QTrainingSpec spec = rcal_spec(s);
  RcalObjective<float> objective(s);
  const QLoss loss = [&](nn::Network<float>& net, const QBatch& b, const nn::Network<float>*,
                         bool grads) {
    return objective.evaluate(net, b.x, b.actions, b.next, b.not_done, grads).total;
  };
  const int obs_dim = split.train.obs_dim(), num_actions = split.train.num_actions;
  return q_model_from<RcalModel>(
      train_q_network(split, spec,
                      rcal_architecture(s, std::max(obs_dim, 1), std::max(num_actions, 1)), loss,
                      seed, progress, selection),
      s, split);
}

RowMatrixF RcalModel::q_values(const RowMatrixF& obs) const {
  return network.predict(0, normalised_observations(normalizer, obs, obs_dim, "rcal model"));
}

std::vector<double> RcalModel::rewards(const RowMatrixF& obs, std::span<const int32_t> actions,
                                       const RowMatrixF& next_obs,
                                       std::span<const uint8_t> terminated) const {
  const auto n = static_cast<std::size_t>(obs.rows());
  require(actions.size() == n && terminated.size() == n && next_obs.rows() == obs.rows(),
          "rcal rewards: {} observations, {} actions, {} next observations, {} flags", n,
          actions.size(), next_obs.rows(), terminated.size());
  const RowMatrixF q = q_values(obs), q_next = q_values(next_obs);
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    require(actions[i] >= 0 && actions[i] < num_actions, "rcal rewards: action {} out of range",
            actions[i]);
    const auto b = static_cast<Eigen::Index>(i);
    r[i] = static_cast<double>(q(b, actions[i])) -
           (terminated[i] ? 0.0 : settings.gamma * static_cast<double>(q_next.row(b).maxCoeff()));
  }
  return r;
}

std::vector<double> RcalModel::rewards(const Dataset& d) const {
  return rewards(d.observations, d.actions, d.next_observations, d.terminated);
}

std::shared_ptr<rl::QPolicy> RcalModel::greedy_policy() const {
  return std::make_shared<rl::QPolicy>(network, normalizer);
}

void save_rcal(const std::filesystem::path& path, const RcalModel& model) {
  save_q_model(path, model, "rcal");
}

RcalModel load_rcal(const std::filesystem::path& path) {
  return load_q_model<RcalModel>(path, "rcal");
}

}  // namespace batchirl::il
