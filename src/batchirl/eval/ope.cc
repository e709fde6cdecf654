#include "batchirl/eval/ope.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/core/limits.h"
#include "batchirl/core/progress.h"
#include "batchirl/core/rng.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/losses.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl {
using nlohmann::json;

namespace {

void check_gamma(double gamma, const char* who) {
  require(std::isfinite(gamma) && gamma >= 0.0 && gamma < 1.0,
          "{}: gamma: must be in [0, 1), got {}", who, gamma);
}

void check_interval(int bootstrap, double ci_level, const char* who) {
  require(bootstrap >= 1, "{}: bootstrap: must be >= 1, got {}", who, bootstrap);
  require(std::isfinite(ci_level) && ci_level > 0.0 && ci_level < 1.0,
          "{}: ci_level: must be in (0, 1), got {}", who, ci_level);
}

// What both estimators need of the data, the rewards and a policy.
void check_data(const Dataset& data, const OpeRewards& rewards, const char* who) {
  require(data.action_kind == ActionKind::kDiscrete,
          "{}: the dataset has continuous actions; OPE here needs discrete ones", who);
  require(data.num_episodes() > 0 && data.num_transitions() > 0, "{}: the dataset is empty", who);
  require(data.num_actions > 0, "{}: the dataset has no actions (num_actions 0)", who);
  require(static_cast<int64_t>(rewards.values.size()) == data.num_transitions(),
          "{}: rewards: {} values for {} transitions", who, rewards.values.size(),
          data.num_transitions());
  for (std::size_t i = 0; i < rewards.values.size(); ++i)
    require(std::isfinite(rewards.values[i]), "{}: rewards: transition {} has reward {} ({})", who,
            i, rewards.values[i], rewards.kind);
}

void check_policy(const Policy& p, const Dataset& data, const char* who, const char* role) {
  require(p.num_actions() > 0, "{}: {} policy {} has no discrete actions", who, role, p.name());
  require(p.obs_dim() == data.obs_dim(),
          "{}: {} policy {} takes {} observation values, the data has {}", who, role, p.name(),
          p.obs_dim(), data.obs_dim());
  require(p.num_actions() == data.num_actions, "{}: {} policy {} has {} actions, the data has {}",
          who, role, p.name(), p.num_actions(), data.num_actions);
}

// π(·|s) for every row of obs, checked to be a distribution (a NaN from a broken model must not
// turn into a silent estimate).
RowMatrixF probabilities(const Policy& p, const RowMatrixF& obs, const char* who,
                         const char* role) {
  RowMatrixF probs;
  p.probabilities(obs, probs);
  require(probs.rows() == obs.rows() && probs.cols() == p.num_actions(),
          "{}: {} policy {} gave a {}x{} table for {} rows", who, role, p.name(), probs.rows(),
          probs.cols(), obs.rows());
  for (Eigen::Index i = 0; i < probs.rows(); ++i) {
    double sum = 0.0;
    for (Eigen::Index a = 0; a < probs.cols(); ++a) {
      const float v = probs(i, a);
      require(std::isfinite(v) && v >= 0.0f, "{}: {} policy {}: probability {} at row {}", who,
              role, p.name(), v, i);
      sum += v;
    }
    require(std::abs(sum - 1.0) < 1e-3, "{}: {} policy {}: probabilities of row {} sum to {}", who,
            role, p.name(), i, sum);
  }
  return probs;
}

// The percentile interval of values (sorted in place); NaNs are left out.
std::pair<double, double> percentile_interval(std::vector<double> values, double level) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }),
               values.end());
  if (values.empty()) return {std::nan(""), std::nan("")};
  std::sort(values.begin(), values.end());
  // Linear interpolation between order statistics (numpy.percentile's default).
  auto at = [&](double q) {
    const double pos = q * static_cast<double>(values.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, values.size() - 1);
    return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
  };
  const double tail = (1.0 - level) / 2.0;
  return {at(tail), at(1.0 - tail)};
}

// B resamples of n episode ids with replacement, in a fixed order from seed.
template <typename Estimate>
std::vector<double> bootstrap(int n, int resamples, uint64_t seed, Estimate estimate) {
  Pcg64 rng(seed);
  std::vector<int> ids(static_cast<std::size_t>(n));
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(resamples));
  for (int b = 0; b < resamples; ++b) {
    for (int& id : ids) id = static_cast<int>(rng.below(static_cast<uint64_t>(n)));
    out.push_back(estimate(std::span<const int>(ids)));
  }
  return out;
}

}  // namespace

OpeRewards recorded_rewards(const Dataset& data) {
  OpeRewards r{"recorded", data.rewards};
  for (std::size_t i = 0; i < r.values.size(); ++i)
    require(std::isfinite(r.values[i]), "rewards: transition {} has a recorded reward of {}", i,
            r.values[i]);
  return r;
}

OpeRewards linear_rewards(const Dataset& data, const FeatureMap& phi, const Eigen::VectorXd& w) {
  require(data.action_kind == ActionKind::kDiscrete,
          "learned reward: the dataset has continuous actions; φ takes discrete ones");
  require(phi.obs_dim() == data.obs_dim() && phi.num_actions() == data.num_actions,
          "learned reward: features {} ({} obs, {} actions) do not fit the data ({} obs, {} "
          "actions)",
          phi.name(), phi.obs_dim(), phi.num_actions(), data.obs_dim(), data.num_actions);
  require(w.size() == phi.dim(), "learned reward: w has {} values but features {} have {}",
          w.size(), phi.name(), phi.dim());
  OpeRewards r{"learned", {}};
  if (data.num_transitions() == 0) return r;
  RowMatrixD f;
  phi.features(data.observations, data.actions, f);
  const Eigen::VectorXd v = f * w;
  r.values.assign(v.data(), v.data() + v.size());
  return r;
}

OpeRewards function_rewards(const Dataset& data, const RewardFunction& reward, std::string kind) {
  require(static_cast<bool>(reward), "learned reward: no reward function given");
  require(data.action_kind == ActionKind::kDiscrete,
          "learned reward: the dataset has continuous actions");
  OpeRewards r{std::move(kind), {}};
  r.values.resize(static_cast<std::size_t>(data.num_transitions()));
  for (int64_t i = 0; i < data.num_transitions(); ++i) {
    const auto row = data.observations.row(i);
    r.values[static_cast<std::size_t>(i)] =
        reward(std::span<const float>(row.data(), static_cast<std::size_t>(row.size())),
               data.actions[static_cast<std::size_t>(i)]);
  }
  return r;
}

void validate(const FqeSettings& s) {
  check_gamma(s.gamma, "fqe");
  require(!s.hidden.empty(), "fqe: hidden: needs at least one layer");
  for (int w : s.hidden)
    require(w > 0 && w <= limits::kMaxLayerWidth, "fqe: hidden: width {} is not in [1, {}]", w,
            limits::kMaxLayerWidth);
  require(std::isfinite(s.lr) && s.lr > 0, "fqe: lr: must be > 0, got {}", s.lr);
  require(s.batch_size > 0, "fqe: batch_size: must be > 0, got {}", s.batch_size);
  require(s.iterations > 0, "fqe: iterations: must be > 0, got {}", s.iterations);
  require(s.target_update_every > 0, "fqe: target_update_every: must be > 0, got {}",
          s.target_update_every);
  require(std::isfinite(s.grad_clip_norm) && s.grad_clip_norm > 0,
          "fqe: grad_clip_norm: must be > 0, got {}", s.grad_clip_norm);
  check_interval(s.bootstrap, s.ci_level, "fqe");
}

void validate(const WisSettings& s) {
  check_gamma(s.gamma, "wis");
  require(std::isfinite(s.behaviour_floor) && s.behaviour_floor > 0 && s.behaviour_floor <= 1,
          "wis: behaviour_floor: must be in (0, 1], got {}", s.behaviour_floor);
  check_interval(s.bootstrap, s.ci_level, "wis");
}

OpeResult fqe(const Dataset& data, const Policy& policy, const OpeRewards& rewards,
              const FqeSettings& s) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(s);
  check_data(data, rewards, "fqe");
  require_next_observations(data, "fqe");
  check_policy(policy, data, "fqe", "evaluated");
  const Eigen::Index n = data.num_transitions();
  const int na = data.num_actions;

  // π(·|s′) never changes: once for the whole run; π(·|s0) too, before any training, so that a
  // broken policy fails at once.
  const RowMatrixF next_probs = probabilities(policy, data.next_observations, "fqe", "evaluated");
  const int episodes = data.num_episodes();
  RowMatrixF starts(episodes, data.obs_dim());
  for (int e = 0; e < episodes; ++e) starts.row(e) = data.observations.row(data.episode_begin(e));
  const RowMatrixF start_probs = probabilities(policy, starts, "fqe", "evaluated");
  // The network sees standardised states and learns q̃ = (1−γ)·Q / c with c = mean |r|: values of
  // order one whatever the reward's scale or the horizon, so one learning rate serves CartPole's
  // Q ≈ 100 and a learned reward's Q ≈ 0.01 alike.
  double c = 0.0;
  for (double r : rewards.values) c += std::abs(r);
  c /= static_cast<double>(n);
  if (!(c > 0)) c = 1.0;
  const double to_q = c / (1.0 - s.gamma);  // Q = to_q · q̃
  const Normalizer fit = Normalizer::fit(data);
  const nn::Normalizer norm = nn::make_normalizer(fit.mean, fit.std);
  RowMatrixF obs = data.observations, next_obs = data.next_observations;
  norm.apply(obs);
  norm.apply(next_obs);
  Eigen::VectorXf r_scaled(n);
  for (Eigen::Index i = 0; i < n; ++i)
    r_scaled[i] = static_cast<float>((1.0 - s.gamma) * rewards.values[i] / c);

  nn::Network<float> online(rl::q_architecture(data.obs_dim(), na, s.hidden), s.seed);
  nn::AdamSettings as;
  as.lr = s.lr;
  nn::Adam<float> adam(as, online.num_params());
  Pcg64 rng(s.seed + 1);

  // y_i = r̃_i + γ (1 − terminated_i) Σ_a π(a|s′_i) q̃_k(s′_i, a) for every transition, from a
  // frozen copy q̃_k of the network (truncated transitions bootstrap).
  Eigen::VectorXf targets(n);
  auto refresh_targets = [&](const nn::Network<float>& frozen) {
    constexpr Eigen::Index kChunk = 4096;
    for (Eigen::Index lo = 0; lo < n; lo += kChunk) {
      const Eigen::Index m = std::min(kChunk, n - lo);
      const RowMatrixF q_next = frozen.predict(0, next_obs.middleRows(lo, m));
      for (Eigen::Index k = 0; k < m; ++k) {
        const Eigen::Index i = lo + k;
        const float v = data.terminated[static_cast<std::size_t>(i)]
                            ? 0.0f
                            : q_next.row(k).dot(next_probs.row(i));
        targets[i] = r_scaled[i] + static_cast<float>(s.gamma) * v;
      }
    }
  };

  const int batch = s.batch_size;
  RowMatrixF s_batch(batch, data.obs_dim()), dq;
  std::vector<int> a_batch(static_cast<std::size_t>(batch));
  Eigen::VectorXf y_batch(batch), td;
  const Eigen::VectorXf no_weights;
  const double squared = std::numeric_limits<double>::infinity();  // Huber with δ = ∞: ½x²
  for (int64_t it = 0; it < s.iterations; ++it) {
    if (it % s.target_update_every == 0) refresh_targets(online);
    for (int b = 0; b < batch; ++b) {
      const auto i = static_cast<Eigen::Index>(rng.below(static_cast<uint64_t>(n)));
      s_batch.row(b) = obs.row(i);
      a_batch[static_cast<std::size_t>(b)] = data.actions[static_cast<std::size_t>(i)];
      y_batch[b] = targets[i];
    }
    const RowMatrixF& q = online.forward(0, s_batch);
    nn::huber_selected<float>(q, a_batch, y_batch, no_weights, dq, td, squared);
    online.zero_grad();
    online.backward(0, dq);
    nn::clip_grad_norm(online.grads(), s.grad_clip_norm);
    adam.step(online.params(), online.grads());
  }

  // Diagnostics: how far the final Q is from its own last targets (against the final network).
  refresh_targets(online);
  double sq = 0.0;
  {
    const RowMatrixF q_all = online.predict(0, obs);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double d = (q_all(i, data.actions[static_cast<std::size_t>(i)]) - targets[i]) * to_q;
      sq += d * d;
    }
  }

  // V(s0_e) = Σ_a π(a|s0_e) Q(s0_e, a) for each episode's first state.
  RowMatrixF starts_norm = starts;
  norm.apply(starts_norm);
  const RowMatrixF q0 = online.predict(0, starts_norm);
  std::vector<double> v0(static_cast<std::size_t>(episodes));
  for (int e = 0; e < episodes; ++e)
    v0[static_cast<std::size_t>(e)] = to_q * static_cast<double>(q0.row(e).dot(start_probs.row(e)));
  auto mean_of = [&](std::span<const int> ids) {
    double total = 0.0;
    for (int id : ids) total += v0[static_cast<std::size_t>(id)];
    return total / static_cast<double>(ids.size());
  };
  std::vector<int> all(static_cast<std::size_t>(episodes));
  std::iota(all.begin(), all.end(), 0);

  OpeResult out;
  out.method = "fqe";
  out.reward = rewards.kind;
  out.estimate = mean_of(all);
  out.replicates = bootstrap(episodes, s.bootstrap, s.seed + 2, mean_of);
  std::tie(out.ci_low, out.ci_high) = percentile_interval(out.replicates, s.ci_level);
  out.ci_level = s.ci_level;
  out.ci = "start-state bootstrap, Q fitted once";
  out.horizon = "infinite (truncated transitions bootstrap)";
  out.gamma = s.gamma;
  out.episodes = episodes;
  out.transitions = n;
  out.bellman_rmse = std::sqrt(sq / static_cast<double>(n));
  out.settings = settings_to_json(s);
  out.seconds = seconds_since(t0);
  return out;
}

double pdwis_estimate(const std::vector<std::vector<double>>& ratios,
                      const std::vector<std::vector<double>>& rewards, std::span<const int> ids,
                      double gamma, int* weighted_steps) {
  std::size_t horizon = 0;
  for (int id : ids) horizon = std::max(horizon, ratios[static_cast<std::size_t>(id)].size());
  // weight[k] = ρ of episode ids[k] up to step t; held at its last value once the episode ended.
  std::vector<double> weight(ids.size(), 1.0);
  double value = 0.0, discount = 1.0;
  int weighted = 0;
  for (std::size_t t = 0; t < horizon; ++t) {
    double num = 0.0, den = 0.0;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const auto& rho = ratios[static_cast<std::size_t>(ids[k])];
      if (t < rho.size()) {
        weight[k] *= rho[t];
        num += weight[k] * rewards[static_cast<std::size_t>(ids[k])][t];
      }
      den += weight[k];
    }
    if (t == 0 && !(den > 0)) return std::nan("");
    // den = 0 later: no episode π could have produced is left; it adds nothing from here on.
    if (den > 0) {
      value += discount * num / den;
      ++weighted;
    }
    discount *= gamma;
  }
  if (weighted_steps != nullptr) *weighted_steps = weighted;
  return value;
}

OpeResult wis(const Dataset& data, const Policy& policy, const Policy& behaviour,
              const OpeRewards& rewards, const WisSettings& s) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(s);
  check_data(data, rewards, "wis");
  // Per-decision weights multiply π/b over every step taken; a subsampled episode lacks some.
  require(data.time_steps_are_consecutive(),
          "wis: the dataset's time index skips steps (subsampled episodes): importance weights "
          "need every step of an episode (use fqe)");
  check_policy(policy, data, "wis", "evaluated");
  check_policy(behaviour, data, "wis", "behaviour");
  const RowMatrixF pi = probabilities(policy, data.observations, "wis", "evaluated");
  const RowMatrixF b = probabilities(behaviour, data.observations, "wis", "behaviour");

  const int episodes = data.num_episodes();
  std::vector<std::vector<double>> ratios(static_cast<std::size_t>(episodes)),
      r(static_cast<std::size_t>(episodes));
  std::vector<double> final_weight(static_cast<std::size_t>(episodes), 1.0);
  for (int e = 0; e < episodes; ++e) {
    auto& rho = ratios[static_cast<std::size_t>(e)];
    auto& re = r[static_cast<std::size_t>(e)];
    for (int64_t i = data.episode_begin(e); i < data.episode_end(e); ++i) {
      const int a = data.actions[static_cast<std::size_t>(i)];
      const double ratio =
          static_cast<double>(pi(i, a)) / std::max(static_cast<double>(b(i, a)), s.behaviour_floor);
      rho.push_back(ratio);
      re.push_back(rewards.values[static_cast<std::size_t>(i)]);
      final_weight[static_cast<std::size_t>(e)] *= ratio;
    }
  }
  std::vector<int> all(static_cast<std::size_t>(episodes));
  std::iota(all.begin(), all.end(), 0);
  int weighted_steps = 0;
  const double estimate = pdwis_estimate(ratios, r, all, s.gamma, &weighted_steps);

  OpeResult out;
  out.method = "wis";
  if (std::isnan(estimate))
    out.note = fmt::format(
        "the evaluated policy {} gives probability 0 to the first action of every episode: "
        "nothing to weight (see fqe)",
        policy.name());
  out.reward = rewards.kind;
  out.estimate = estimate;
  out.replicates = bootstrap(episodes, s.bootstrap, s.seed, [&](std::span<const int> ids) {
    return pdwis_estimate(ratios, r, ids, s.gamma);
  });
  std::tie(out.ci_low, out.ci_high) = percentile_interval(out.replicates, s.ci_level);
  out.ci_level = s.ci_level;
  out.ci = "episode bootstrap";
  out.horizon = "recorded episodes";
  out.gamma = s.gamma;
  out.episodes = episodes;
  out.transitions = data.num_transitions();
  double sum = 0.0, sum_sq = 0.0;
  int nonzero = 0;
  for (double w : final_weight) {
    sum += w;
    sum_sq += w * w;
    nonzero += w > 0 ? 1 : 0;
  }
  out.ess = sum_sq > 0 ? sum * sum / sum_sq : 0.0;
  out.nonzero_weight_episodes = nonzero;
  out.weighted_steps = weighted_steps;
  int64_t longest = 0;
  for (int e = 0; e < episodes; ++e) longest = std::max(longest, data.episode_length(e));
  out.longest_episode = static_cast<int>(longest);
  out.settings = settings_to_json(s);
  out.seconds = seconds_since(t0);
  return out;
}

namespace {

// One-hot on argmax π(·|s), ties to the lowest index (Policy::act's greedy rule).
class GreedyOf final : public Policy {
 public:
  explicit GreedyOf(std::shared_ptr<const Policy> p) : p_(std::move(p)) {}
  int num_actions() const override { return p_->num_actions(); }
  int obs_dim() const override { return p_->obs_dim(); }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    RowMatrixF soft;
    p_->probabilities(obs, soft);
    probs.setZero(soft.rows(), soft.cols());
    for (Eigen::Index i = 0; i < soft.rows(); ++i) {
      const auto row = soft.row(i);
      probs(i, argmax(std::span<const float>(row.data(), static_cast<std::size_t>(row.size())))) =
          1.0f;
    }
  }
  void action_scores(const RowMatrixF& obs, RowMatrixF& scores) const override {
    p_->action_scores(obs, scores);
  }
  std::string name() const override { return p_->name() + " (greedy)"; }

 private:
  std::shared_ptr<const Policy> p_;
};

}  // namespace

std::shared_ptr<const Policy> as_evaluated(std::shared_ptr<const Policy> policy) {
  require(policy != nullptr, "ope: no policy");
  require(dynamic_cast<const MixturePolicy*>(policy.get()) == nullptr,
          "ope: a mixture is evaluated component by component (combine_mixture)");
  require(policy->num_actions() > 0, "ope: policy {} has no discrete actions", policy->name());
  if (is_uniform_random(*policy)) return policy;
  return std::make_shared<GreedyOf>(std::move(policy));
}

OpeResult combine_mixture(const std::vector<OpeResult>& parts, const std::vector<double>& weights) {
  require(!parts.empty() && parts.size() == weights.size(),
          "ope: a mixture needs one result per weight ({} results, {} weights)", parts.size(),
          weights.size());
  OpeResult out = parts.front();
  out.estimate = 0.0;
  out.replicates.assign(parts.front().replicates.size(), 0.0);
  out.components.clear();
  out.component_weights.clear();
  out.ess.reset();
  out.nonzero_weight_episodes.reset();
  out.weighted_steps.reset();
  out.bellman_rmse.reset();
  out.seconds = 0.0;
  for (std::size_t j = 0; j < parts.size(); ++j) {
    const OpeResult& p = parts[j];
    require(p.method == out.method && p.reward == out.reward && p.episodes == out.episodes &&
                p.replicates.size() == out.replicates.size(),
            "ope: mixture component {} was not estimated like the first", j);
    out.estimate += weights[j] * p.estimate;
    for (std::size_t b = 0; b < p.replicates.size(); ++b)
      out.replicates[b] += weights[j] * p.replicates[b];
    out.seconds += p.seconds;
    out.components.push_back(p);
    out.component_weights.push_back(weights[j]);
  }
  std::tie(out.ci_low, out.ci_high) = percentile_interval(out.replicates, out.ci_level);
  out.ci += " (paired over the mixture's components)";
  return out;
}

json to_json(const OpeResult& r) {
  json j = {{"method", r.method},
            {"estimate", finite_or_null(r.estimate)},
            {"ci_low", finite_or_null(r.ci_low)},
            {"ci_high", finite_or_null(r.ci_high)},
            {"ci_level", r.ci_level},
            {"ci", r.ci},
            {"reward", r.reward},
            {"horizon", r.horizon},
            {"gamma", r.gamma},
            {"episodes", r.episodes},
            {"transitions", r.transitions},
            {"seconds", r.seconds},
            {"settings", r.settings}};
  j["ess"] = r.ess ? finite_or_null(*r.ess) : json(nullptr);
  if (r.nonzero_weight_episodes) j["nonzero_weight_episodes"] = *r.nonzero_weight_episodes;
  if (r.weighted_steps) j["weighted_steps"] = *r.weighted_steps;
  if (!r.note.empty()) j["note"] = r.note;
  if (r.longest_episode) j["longest_episode"] = *r.longest_episode;
  if (r.bellman_rmse) j["bellman_rmse"] = finite_or_null(*r.bellman_rmse);
  if (!r.components.empty()) {
    json parts = json::array();
    for (std::size_t k = 0; k < r.components.size(); ++k) {
      json p = to_json(r.components[k]);
      p.erase("settings");
      p["weight"] = r.component_weights[k];
      parts.push_back(p);
    }
    j["components"] = parts;
  }
  return j;
}

std::string support_warning(const ActionSupport& s) {
  if (s.support_share() >= kOpeSupportWarnBelow) return "";
  const double off = 100.0 * (1.0 - s.support_share());
  if (s.behaviour_supported_share) {
    return fmt::format(
        "the policy puts {:.0f}% of its probability on actions the behaviour model gives less "
        "than {} on this batch; FQE extrapolates there and WIS has few episodes to weight, so "
        "read both with care",
        off, s.threshold);
  }
  return fmt::format(
      "the policy takes an action other than the logged one in {:.0f}% of this batch's states; "
      "FQE extrapolates there, so read its estimate with care",
      off);
}

ActionSupport action_support(const Dataset& data, const Policy& policy, const Policy* behaviour,
                             double threshold) {
  require(std::isfinite(threshold) && threshold >= 0.0 && threshold <= 1.0,
          "ope: support threshold must be in [0, 1], got {}", threshold);
  require(data.num_transitions() > 0, "ope: support: the dataset is empty");
  check_policy(policy, data, "ope", "evaluated");
  const RowMatrixF pi = probabilities(policy, data.observations, "ope", "evaluated");
  RowMatrixF b;
  if (behaviour != nullptr) {
    check_policy(*behaviour, data, "ope", "behaviour");
    b = probabilities(*behaviour, data.observations, "ope", "behaviour");
  }
  ActionSupport s;
  s.threshold = threshold;
  double logged = 0.0, supported = 0.0;
  for (Eigen::Index i = 0; i < pi.rows(); ++i) {
    logged += pi(i, data.actions[static_cast<std::size_t>(i)]);
    if (behaviour != nullptr)
      for (Eigen::Index a = 0; a < pi.cols(); ++a)
        if (b(i, a) >= threshold) supported += pi(i, a);
  }
  const double n = static_cast<double>(pi.rows());
  s.logged_action_share = logged / n;
  if (behaviour != nullptr) s.behaviour_supported_share = supported / n;
  s.warning = support_warning(s);
  return s;
}

nlohmann::json to_json(const ActionSupport& s) {
  nlohmann::json j = {
      {"logged_action_share", s.logged_action_share},
      {"behaviour_supported_share", s.behaviour_supported_share
                                        ? nlohmann::json(*s.behaviour_supported_share)
                                        : nlohmann::json(nullptr)},
      {"threshold", s.threshold},
      {"support_share", s.support_share()},
      {"warning", s.warning.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.warning)}};
  return j;
}

}  // namespace batchirl
