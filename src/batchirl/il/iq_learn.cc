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
#include "batchirl/nn/losses.h"

namespace batchirl::il {
using nlohmann::json;

void validate(const IqLearnSettings& s) {
  require(!s.hidden.empty(), "hidden: needs at least one layer");
  for (int h : s.hidden) require(h > 0, "hidden: widths must be > 0, got {}", h);
  require(std::isfinite(s.temperature) && s.temperature > 0, "temperature: must be > 0, got {}",
          s.temperature);
  require(std::isfinite(s.gamma) && s.gamma >= 0 && s.gamma < 1, "gamma: must be in [0, 1), got {}",
          s.gamma);
  require(std::isfinite(s.chi2_alpha) && s.chi2_alpha > 0, "chi2_alpha: must be > 0, got {}",
          s.chi2_alpha);
  require(s.target_update_every >= 0, "target_update_every: must be >= 0, got {}",
          s.target_update_every);
  require(std::isfinite(s.adam.lr) && s.adam.lr > 0, "adam.lr: must be > 0, got {}", s.adam.lr);
  require(s.adam.eps > 0, "adam.eps: must be > 0, got {}", s.adam.eps);
  require(s.adam.beta1 >= 0 && s.adam.beta1 < 1, "adam.beta1: must be in [0, 1), got {}",
          s.adam.beta1);
  require(s.adam.beta2 >= 0 && s.adam.beta2 < 1, "adam.beta2: must be in [0, 1), got {}",
          s.adam.beta2);
  require(s.batch_size > 0, "batch_size: must be > 0, got {}", s.batch_size);
  require(s.steps >= 0, "steps: must be >= 0, got {}", s.steps);
  require(s.eval_every > 0, "eval_every: must be > 0, got {}", s.eval_every);
  require(std::isfinite(s.normalizer_clip) && s.normalizer_clip >= 0,
          "normalizer_clip: must be >= 0, got {}", s.normalizer_clip);
}

nn::Architecture iq_learn_architecture(const IqLearnSettings& s, int obs_dim, int num_actions) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  // Head gain 1, as rl::q_architecture: Q-values must be free to reach their scale quickly.
  arch.parts.push_back(nn::mlp_part("q", s.hidden, num_actions, nn::Activation::kElu, 1.0));
  arch.validate("iq-learn q network");
  return arch;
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

namespace {

RowMatrixF normalised_obs(const nn::Normalizer& norm, const RowMatrixF& obs, int obs_dim,
                          const char* who) {
  require(obs.cols() == obs_dim, "{}: observations have {} columns, need {}", who, obs.cols(),
          obs_dim);
  RowMatrixF x = obs;
  norm.apply(x);
  return x;
}

RowMatrixF episode_starts(const Dataset& d) {
  RowMatrixF s(d.num_episodes(), d.obs_dim());
  for (int e = 0; e < d.num_episodes(); ++e) s.row(e) = d.observations.row(d.episode_begin(e));
  return s;
}

std::vector<float> not_done_of(const Dataset& d) {
  std::vector<float> out(d.terminated.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = d.terminated[i] ? 0.0f : 1.0f;
  return out;
}

// The first k entries of idx become a uniform draw of k distinct entries (partial Fisher-Yates).
void draw_without_replacement(std::vector<int64_t>& idx, std::size_t k, Pcg64& rng) {
  for (std::size_t i = 0; i < k; ++i)
    std::swap(idx[i], idx[i + rng.below(static_cast<uint64_t>(idx.size() - i))]);
}

// NaN (the train loss before any step) as null, since JSON has no NaN, and back.
json numbers_json(const std::vector<double>& v) {
  json out = json::array();
  for (double x : v) out.push_back(finite_or_null(x));
  return out;
}
std::vector<double> numbers_from(const json& j) {
  std::vector<double> out;
  for (const json& x : j)
    out.push_back(x.is_null() ? std::numeric_limits<double>::quiet_NaN() : x.get<double>());
  return out;
}

void check_data(const Dataset& d, const char* which) {
  require(d.action_kind == ActionKind::kDiscrete && d.num_actions > 0,
          "iq-learn: the {} split must have discrete actions", which);
  require(d.num_transitions() > 0, "iq-learn: the {} split is empty", which);
  require(d.next_observations.rows() == d.observations.rows() &&
              d.next_observations.cols() == d.observations.cols(),
          "iq-learn: the {} split needs next observations", which);
}

}  // namespace

IqLearnModel train_iq_learn(const Split& split, const IqLearnSettings& s, uint64_t seed,
                            const IqProgress& progress) {
  validate(s);
  const Dataset& train = split.train;
  const Dataset& val = split.validation;
  check_data(train, "train");
  check_data(val, "validation");
  require(val.obs_dim() == train.obs_dim() && val.num_actions == train.num_actions,
          "iq-learn: train and validation splits disagree on dimensions");

  IqLearnModel m;
  m.settings = s;
  m.obs_dim = train.obs_dim();
  m.num_actions = train.num_actions;
  const Normalizer fitted = Normalizer::fit(train);
  m.normalizer = nn::make_normalizer(fitted.mean, fitted.std, s.normalizer_clip);

  const RowMatrixF x = normalised_obs(m.normalizer, train.observations, m.obs_dim, "iq-learn");
  const RowMatrixF xn =
      normalised_obs(m.normalizer, train.next_observations, m.obs_dim, "iq-learn");
  const RowMatrixF x0 = normalised_obs(m.normalizer, episode_starts(train), m.obs_dim, "iq-learn");
  const std::vector<float> nd = not_done_of(train);
  const RowMatrixF vx = normalised_obs(m.normalizer, val.observations, m.obs_dim, "iq-learn");
  const RowMatrixF vxn = normalised_obs(m.normalizer, val.next_observations, m.obs_dim, "iq-learn");
  const RowMatrixF vx0 = normalised_obs(m.normalizer, episode_starts(val), m.obs_dim, "iq-learn");
  const std::vector<float> vnd = not_done_of(val);
  const std::vector<int> vact(val.actions.begin(), val.actions.end());

  Pcg64 rng(seed);
  m.network = nn::Network<float>(iq_learn_architecture(s, m.obs_dim, m.num_actions), rng);
  const bool use_target = s.target_update_every > 0;
  nn::Network<float> target;
  if (use_target) target = m.network;
  nn::Adam<float> adam(s.adam, m.network.num_params());
  IqObjective<float> objective(s);

  const std::size_t n = static_cast<std::size_t>(train.num_transitions());
  const std::size_t bsz = std::min(n, static_cast<std::size_t>(s.batch_size));
  const std::size_t n0 = static_cast<std::size_t>(x0.rows());
  const std::size_t b0 = std::min(n0, static_cast<std::size_t>(s.batch_size));
  std::vector<int64_t> idx(n), idx0(n0);
  std::iota(idx.begin(), idx.end(), 0);
  std::iota(idx0.begin(), idx0.end(), 0);
  RowMatrixF xb(bsz, m.obs_dim), xnb(bsz, m.obs_dim), x0b(b0, m.obs_dim);
  std::vector<int> ab(bsz);
  std::vector<float> ndb(bsz);
  const bool v0 = s.value_loss == IqValueLoss::kV0;

  double loss_sum = 0;
  int64_t loss_count = 0;
  auto evaluate_now = [&](int64_t step) {
    IqObjective<float> val_objective(s);
    const auto terms = val_objective.evaluate(m.network, vx, vact, vxn, vnd, vx0,
                                              use_target ? &target : nullptr, false);
    const RowMatrixF q = m.network.predict(0, vx);
    std::vector<int> best;
    nn::argmax_rows(q, best);
    int64_t hits = 0;
    for (std::size_t i = 0; i < best.size(); ++i) hits += best[i] == vact[i];
    m.history.steps.push_back(step);
    m.history.train_loss.push_back(loss_count > 0 ? loss_sum / static_cast<double>(loss_count)
                                                  : std::numeric_limits<double>::quiet_NaN());
    m.history.val_loss.push_back(terms.total);
    m.history.val_top1.push_back(static_cast<double>(hits) / static_cast<double>(best.size()));
    loss_sum = 0;
    loss_count = 0;
    if (progress) progress(m.history);
  };

  evaluate_now(0);
  for (int64_t step = 1; step <= s.steps; ++step) {
    draw_without_replacement(idx, bsz, rng);
    for (std::size_t k = 0; k < bsz; ++k) {
      const auto i = static_cast<Eigen::Index>(idx[k]);
      xb.row(static_cast<Eigen::Index>(k)) = x.row(i);
      xnb.row(static_cast<Eigen::Index>(k)) = xn.row(i);
      ab[k] = train.actions[static_cast<std::size_t>(i)];
      ndb[k] = nd[static_cast<std::size_t>(i)];
    }
    if (v0) {
      draw_without_replacement(idx0, b0, rng);
      for (std::size_t k = 0; k < b0; ++k)
        x0b.row(static_cast<Eigen::Index>(k)) = x0.row(static_cast<Eigen::Index>(idx0[k]));
    }
    m.network.zero_grad();
    const auto terms =
        objective.evaluate(m.network, xb, ab, xnb, ndb, x0b, use_target ? &target : nullptr, true);
    require(std::isfinite(terms.total),
            "iq-learn: the loss diverged at step {} (try a smaller adam.lr, or divergence chi2)",
            step);
    adam.step(m.network.params(), m.network.grads());
    loss_sum += terms.total;
    ++loss_count;
    if (use_target && step % s.target_update_every == 0) target.params() = m.network.params();
    if (step % s.eval_every == 0 || step == s.steps) evaluate_now(step);
  }
  m.history.steps_run = s.steps;
  return m;
}

RowMatrixF IqLearnModel::q_values(const RowMatrixF& obs) const {
  return network.predict(0, normalised_obs(normalizer, obs, obs_dim, "iq-learn model"));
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
  const json meta = {{"kind", "iq_learn"},
                     {"settings", settings_to_json(model.settings)},
                     {"history",
                      {{"steps", model.history.steps},
                       {"train_loss", numbers_json(model.history.train_loss)},
                       {"val_loss", numbers_json(model.history.val_loss)},
                       {"val_top1", numbers_json(model.history.val_top1)},
                       {"steps_run", model.history.steps_run}}}};
  nn::save_model(path, model.network, nn::ModelExtras{model.normalizer, meta.dump()});
}

IqLearnModel load_iq_learn(const std::filesystem::path& path) {
  nn::LoadedModel<float> loaded = nn::load_model<float>(path);
  const std::string where = path.string() + ": metadata";
  json meta;
  try {
    meta = json::parse(loaded.extras.metadata);
  } catch (const json::exception&) {
    fail("{}: not JSON", where);
  }
  require(meta.is_object() && meta.value("kind", "") == "iq_learn", "{}: kind: not \"iq_learn\"",
          where);
  require(loaded.extras.normalizer.has_value(), "{}: normalizer: missing", path.string());
  IqLearnModel m;
  require(meta.contains("settings"), "{}: settings: missing", where);
  m.settings = settings_from_json<IqLearnSettings>(meta["settings"], where + ": settings");
  m.network = std::move(loaded.network);
  m.normalizer = *loaded.extras.normalizer;
  const nn::Architecture& arch = m.network.architecture();
  require(arch.parts.size() == 1 && arch.parts[0].name == "q" && arch.parts[0].source.empty(),
          "{}: architecture: not a Q-network (one part \"q\")", path.string());
  m.obs_dim = arch.input_dim;
  m.num_actions = m.network.output_dim(0);
  require(m.normalizer.mean.size() == m.obs_dim, "{}: normalizer: {} entries, input {}",
          path.string(), m.normalizer.mean.size(), m.obs_dim);
  if (meta.contains("history") && meta["history"].is_object()) {
    try {
      const json& h = meta["history"];
      m.history.steps = h.at("steps").get<std::vector<int64_t>>();
      m.history.train_loss = numbers_from(h.at("train_loss"));
      m.history.val_loss = numbers_from(h.at("val_loss"));
      m.history.val_top1 = numbers_from(h.at("val_top1"));
      m.history.steps_run = h.at("steps_run").get<int64_t>();
    } catch (const json::exception&) {
      fail("{}: history: malformed", where);
    }
  }
  return m;
}

}  // namespace batchirl::il
