#include "batchirl/rl/trpo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/core/limits.h"
#include "batchirl/rl/dqn_checkpoint.h"
#include "batchirl/rl/gae.h"
#include "batchirl/rl/trust_region.h"

namespace batchirl::rl {

namespace {

void require_trpo_positive(bool ok, const char* field) {
  require(ok, "trpo settings: {} must be positive", field);
}

void check_hidden(const std::vector<int>& hidden, const char* field) {
  require(!hidden.empty(), "trpo settings: {} must list at least one layer width", field);
  for (int h : hidden)
    require(h > 0 && h <= limits::kMaxLayerWidth, "trpo settings: {}: width {} is not in [1, {}]",
            field, h, limits::kMaxLayerWidth);
}

// Where one episode's steps lie in the batch and how it ended.
struct EpisodeSpan {
  int64_t begin = 0, length = 0;
  bool terminated = false;
  bool cut = false;  // cut at batch_steps in an env without a time limit (not a whole episode)
  std::vector<float> final_obs;  // s_T, for the bootstrap of a truncated episode
  int final_t = 0;
  double env_return = 0;
};

}  // namespace

void validate(const TrpoSettings& s) {
  check_hidden(s.hidden, "hidden");
  check_hidden(s.vf_hidden, "vf_hidden");
  require(std::isfinite(s.log_std_init), "trpo settings: log_std_init must be finite");
  require_trpo_positive(s.max_kl > 0, "max_kl");
  require_trpo_positive(s.cg_iters > 0, "cg_iters");
  require(s.cg_damping >= 0, "trpo settings: cg_damping must be >= 0, got {}", s.cg_damping);
  require_trpo_positive(s.line_search_backtracks > 0, "line_search_backtracks");
  require(s.line_search_accept_ratio >= 0 && s.line_search_accept_ratio < 1,
          "trpo settings: line_search_accept_ratio must be in [0, 1), got {}",
          s.line_search_accept_ratio);
  require(s.gamma >= 0 && s.gamma <= 1, "trpo settings: gamma must be in [0, 1], got {}", s.gamma);
  require(s.lam >= 0 && s.lam <= 1, "trpo settings: lam must be in [0, 1], got {}", s.lam);
  require_trpo_positive(s.batch_steps > 0, "batch_steps");
  require(s.batch_steps <= limits::kMaxBufferCapacity,
          "trpo settings: batch_steps {} is over the cap of {}", s.batch_steps,
          limits::kMaxBufferCapacity);
  require(s.iterations >= 0, "trpo settings: iterations must be >= 0, got {}", s.iterations);
  require_trpo_positive(s.vf_lr > 0, "vf_lr");
  require(s.vf_epochs >= 0, "trpo settings: vf_epochs must be >= 0, got {}", s.vf_epochs);
  require_trpo_positive(s.vf_batch_size > 0, "vf_batch_size");
}

// ---- RunningMeanStd ----

RunningMeanStd::RunningMeanStd(int dim)
    : mean_(Eigen::VectorXd::Zero(dim)), m2_(Eigen::VectorXd::Zero(dim)) {}

void RunningMeanStd::update(const RowMatrixD& x) {
  require(x.cols() == mean_.size(), "running mean/std: {} columns, expected {}", x.cols(),
          mean_.size());
  const int64_t nb = x.rows();
  if (nb == 0) return;
  const Eigen::VectorXd mb = x.colwise().mean().transpose();
  const Eigen::VectorXd m2b = (x.rowwise() - mb.transpose()).array().square().colwise().sum();
  const double n = static_cast<double>(count_), m = static_cast<double>(nb);
  const Eigen::VectorXd delta = mb - mean_;
  mean_ += delta * (m / (n + m));
  m2_ += m2b + delta.cwiseAbs2() * (n * m / (n + m));
  count_ += nb;
}

Eigen::VectorXd RunningMeanStd::variance() const {
  if (count_ == 0) return Eigen::VectorXd::Zero(mean_.size());
  return m2_ / static_cast<double>(count_);
}

nn::Normalizer RunningMeanStd::normalizer() const {
  nn::Normalizer n;
  n.mean = mean_;
  n.std = (variance().array() + 1e-8).sqrt();
  return n;
}

void RunningMeanStd::restore(int64_t count, const Eigen::VectorXd& mean,
                             const Eigen::VectorXd& m2) {
  require(count >= 0 && mean.size() == mean_.size() && m2.size() == m2_.size(),
          "running mean/std: restore of width {} (count {}) into width {}", mean.size(), count,
          mean_.size());
  count_ = count;
  mean_ = mean;
  m2_ = m2;
}

// ---- TrpoValueFunction ----

TrpoValueFunction::TrpoValueFunction(int input_dim, const TrpoSettings& settings)
    : rng_(settings.seed + 2), epochs_(settings.vf_epochs), batch_size_(settings.vf_batch_size) {
  nn::Architecture arch;
  arch.input_dim = input_dim;
  // A head of gain 1 (baselines' value heads): the targets are standardised, so O(1) outputs fit.
  arch.parts.push_back(nn::mlp_part("v", settings.vf_hidden, 1, nn::Activation::kTanh, 1.0));
  net_ = nn::Network<double>(arch, settings.seed + 1);
  nn::AdamSettings adam;
  adam.lr = settings.vf_lr;
  adam.eps = 1e-8;
  adam_ = nn::Adam<double>(adam, net_.num_params());
}

Eigen::VectorXd TrpoValueFunction::predict(const RowMatrixD& x) const {
  return (net_.predict(0, x).col(0).array() * sigma_ + mu_).matrix();
}

double TrpoValueFunction::fit(const RowMatrixD& x, const Eigen::VectorXd& targets) {
  const Eigen::Index n = x.rows();
  require(targets.size() == n, "value function: {} targets for {} rows", targets.size(), n);
  if (n == 0) return 0.0;
  // New standardisation; rescale the output layer so that V is unchanged by it (PopArt).
  const double new_mu = targets.mean();
  const double new_sigma = std::max(std::sqrt((targets.array() - new_mu).square().mean()), 1e-6);
  const int last = net_.num_layers(0) - 1;
  net_.weight(0, last) *= sigma_ / new_sigma;
  auto b = net_.bias(0, last);
  b = ((b.array() * sigma_ + mu_ - new_mu) / new_sigma).matrix();
  mu_ = new_mu;
  sigma_ = new_sigma;
  const Eigen::VectorXd y = (targets.array() - mu_) / sigma_;

  std::vector<Eigen::Index> order(n);
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  RowMatrixD xb;
  Eigen::VectorXd yb;
  RowMatrixD d_out;
  double last_loss = 0.0;
  for (int e = 0; e < epochs_; ++e) {
    rng_.shuffle(order.begin(), order.end());
    double loss_sum = 0.0;
    for (Eigen::Index start = 0; start < n; start += batch_size_) {
      const Eigen::Index m = std::min<Eigen::Index>(batch_size_, n - start);
      xb.resize(m, x.cols());
      yb.resize(m);
      for (Eigen::Index i = 0; i < m; ++i) {
        xb.row(i) = x.row(order[start + i]);
        yb[i] = y[order[start + i]];
      }
      const auto& out = net_.forward(0, xb);
      d_out = out;
      d_out.col(0) -= yb;
      loss_sum += d_out.squaredNorm();
      d_out *= 2.0 / static_cast<double>(m);  // d/d(out) of the minibatch's mean squared error
      net_.zero_grad();
      net_.backward(0, d_out);
      adam_.step(net_.params(), net_.grads());
    }
    last_loss = loss_sum / static_cast<double>(n);
  }
  return last_loss;
}

// ---- TrpoTrainer ----

namespace {
int value_input_dim(const EnvSpec& env, const TrpoSettings& s) {
  return env.obs_dim + (s.vf_time_feature && env.max_episode_steps > 0 ? 1 : 0);
}
TrpoSettings validated(const TrpoSettings& s) {
  validate(s);
  return s;
}
}  // namespace

TrpoTrainer::TrpoTrainer(const EnvSpec& env, const TrpoSettings& settings)
    : spec_(env),
      settings_(validated(settings)),
      model_(env.action_space, env.obs_dim, settings.hidden, settings.log_std_init, settings.seed),
      vf_(value_input_dim(env, settings), settings),
      obs_stats_(env.obs_dim),
      // Apart from the reset seeds (seed·2³² + k), whose streams Pcg64(seed) would replay.
      action_rng_(SeedSequence(settings.seed ^ 0x7472706f5f616374ULL)) {}

std::vector<TrpoIterationStats> TrpoTrainer::train(Env& env, const TrpoRewardFn& reward,
                                                   const TrpoCallback& callback) {
  std::vector<TrpoIterationStats> history;
  for (int i = 0; i < settings_.iterations; ++i) {
    history.push_back(iterate(env, reward));
    if (callback) callback(history.back());
    if (history.back().mean_return >= settings_.target_return) break;  // false for NaN
  }
  return history;
}

TrpoIterationStats TrpoTrainer::iterate(Env& env, const TrpoRewardFn& reward) {
  const auto t_start = std::chrono::steady_clock::now();
  const EnvSpec& es = env.spec();
  require(es.obs_dim == spec_.obs_dim && es.action_space.same_kind_and_size(spec_.action_space),
          "trpo: env {} does not match the trainer's {}", es.id, spec_.id);
  const int d = spec_.obs_dim;
  const bool box = spec_.action_space.is_box();
  const bool time_limit = spec_.max_episode_steps > 0;

  // ---- sample whole episodes with a float snapshot of the current policy ----
  const std::shared_ptr<Policy> actor = policy();
  std::vector<float> obs_buf;
  std::vector<double> env_rewards;
  std::vector<int> times;
  ActionBatch acts;
  acts.kind = box ? ActionKind::kContinuous : ActionKind::kDiscrete;
  std::vector<float> act_values;
  std::vector<EpisodeSpan> episodes;
  RowMatrixF o(1, d);
  ActionBatch one;
  std::vector<float> clipped;
  int64_t steps = 0;
  while (steps < settings_.batch_steps) {
    EpisodeSpan ep;
    ep.begin = steps;
    env.reset((settings_.seed << 32) + episodes_started_++);
    for (int t = 0;; ++t) {
      const auto ob = env.observation();
      std::copy(ob.begin(), ob.end(), o.data());
      obs_buf.insert(obs_buf.end(), ob.begin(), ob.end());
      times.push_back(t);
      actor->act(o, &action_rng_, one);
      StepResult r;
      if (box) {
        act_values.insert(act_values.end(), one.values.data(),
                          one.values.data() + one.values.size());
        clipped.assign(one.values.data(), one.values.data() + one.values.size());
        spec_.action_space.clip(clipped);
        r = env.step(ActionView::box(clipped));
      } else {
        acts.indices.push_back(one.indices[0]);
        r = env.step(one.indices[0]);
      }
      env_rewards.push_back(r.reward);
      ep.env_return += r.reward;
      ++steps;
      ep.cut = !time_limit && steps >= settings_.batch_steps && !r.terminated && !r.truncated;
      if (r.terminated || r.truncated || ep.cut) {
        ep.terminated = r.terminated;
        ep.length = steps - ep.begin;
        ep.final_t = t + 1;
        if (!ep.terminated) {
          const auto fo = env.observation();
          ep.final_obs.assign(fo.begin(), fo.end());
        }
        break;
      }
    }
    episodes.push_back(std::move(ep));
  }
  const Eigen::Index n = steps;
  const RowMatrixF obs = Eigen::Map<const RowMatrixF>(obs_buf.data(), n, d);
  if (box)
    acts.values = Eigen::Map<const RowMatrixF>(act_values.data(), n, spec_.action_space.dim());

  // ---- rewards: the env's, or the hook's relabelling ----
  std::vector<double> rewards = env_rewards;
  if (reward) {
    reward(obs, acts, rewards);
    require(static_cast<Eigen::Index>(rewards.size()) == n,
            "trpo: the reward hook returned {} rewards for {} steps", rewards.size(), n);
    for (std::size_t i = 0; i < rewards.size(); ++i)
      require(std::isfinite(rewards[i]),
              "trpo: the reward hook gave a non-finite reward at step {}", i);
  }

  // ---- inputs: normalised observations, and for V the time feature ----
  auto normalise = [&](RowMatrixD x) {
    if (normalizer_) normalizer_->apply(x);
    return x;
  };
  const RowMatrixD x = normalise(obs.cast<double>());
  const int vd = value_input_dim(spec_, settings_);
  auto value_inputs = [&](const RowMatrixD& xs, const std::vector<int>& ts) {
    RowMatrixD v(xs.rows(), vd);
    v.leftCols(d) = xs;
    if (vd > d)
      for (Eigen::Index i = 0; i < xs.rows(); ++i)
        v(i, d) = static_cast<double>(ts[i]) / spec_.max_episode_steps;
    return v;
  };
  const RowMatrixD xv = value_inputs(x, times);
  const Eigen::VectorXd values = vf_.predict(xv);

  // ---- GAE per episode, bootstrapping truncated ones from V(s_T) (see trpo.h) ----
  auto bootstrapped = [&](const EpisodeSpan& ep) {
    return ep.cut || (!ep.terminated && settings_.bootstrap_truncated);
  };
  std::vector<const EpisodeSpan*> boot;
  for (const EpisodeSpan& ep : episodes)
    if (bootstrapped(ep)) boot.push_back(&ep);
  Eigen::VectorXd boot_values;
  if (!boot.empty()) {
    RowMatrixF fo(static_cast<Eigen::Index>(boot.size()), d);
    std::vector<int> ft;
    for (std::size_t i = 0; i < boot.size(); ++i) {
      fo.row(static_cast<Eigen::Index>(i)) =
          Eigen::Map<const Eigen::RowVectorXf>(boot[i]->final_obs.data(), d);
      ft.push_back(boot[i]->final_t);
    }
    boot_values = vf_.predict(value_inputs(normalise(fo.cast<double>()), ft));
  }
  Eigen::VectorXd adv(n), returns(n);
  std::size_t bi = 0;
  for (const EpisodeSpan& ep : episodes) {
    const double bootstrap = bootstrapped(ep) ? boot_values[static_cast<Eigen::Index>(bi++)] : 0.0;
    const auto b = static_cast<std::size_t>(ep.begin), len = static_cast<std::size_t>(ep.length);
    gae(std::span<const double>(rewards).subspan(b, len),
        std::span<const double>(values.data() + b, len), bootstrap, settings_.gamma, settings_.lam,
        std::span<double>(adv.data() + b, len), std::span<double>(returns.data() + b, len));
  }

  TrpoIterationStats st;
  st.iteration = iteration_;
  st.steps = n;
  {
    const double var_ret = (returns.array() - returns.mean()).square().mean();
    const Eigen::VectorXd resid = returns - values;
    const double var_res = (resid.array() - resid.mean()).square().mean();
    st.vf_explained_variance = var_ret > 0 ? 1.0 - var_res / var_ret : 0.0;
  }
  if (settings_.standardize_advantages && n > 1) {
    const double m = adv.mean();
    const double sd = std::sqrt((adv.array() - m).square().mean());
    adv = (adv.array() - m) / (sd + 1e-8);
  }

  // ---- the TRPO step ----
  const TrpoDist old = model_.dist(x);
  const Eigen::VectorXd old_lp = model_.log_prob(old, acts);
  st.entropy = TrpoPolicyModel::mean_entropy(old);
  const Eigen::VectorXd theta0 = model_.params();
  Eigen::VectorXd g;
  const double surr0 = model_.surrogate(x, acts, adv, old_lp, &g);
  if (g.allFinite() && g.squaredNorm() > 0) {
    const double damping = settings_.cg_damping;
    model_.set_params(theta0);
    const FisherOperator fisher(model_, x);
    const MatVec fvp = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return fisher(v) + damping * v;
    };
    const Eigen::VectorXd s = conjugate_gradient(fvp, g, settings_.cg_iters).x;
    // Scale s so that the quadratic model of the KL, ½ sᵀ F s, equals max_kl.
    const double shs = 0.5 * s.dot(fvp(s));
    if (shs > 0 && std::isfinite(shs)) {
      const double lm = std::sqrt(shs / settings_.max_kl);
      const Eigen::VectorXd full_step = s / lm;
      const double expected_rate = g.dot(s) / lm;
      LineSearchSettings ls;
      ls.max_backtracks = settings_.line_search_backtracks;
      ls.accept_ratio = settings_.line_search_accept_ratio;
      ls.max_kl = settings_.max_kl;
      const LineSearchResult r = backtracking_line_search(
          [&](const Eigen::VectorXd& th) {
            model_.set_params(th);
            return model_.surrogate(x, acts, adv, old_lp);
          },
          [&](const Eigen::VectorXd& th) {
            model_.set_params(th);
            return model_.kl(x, old);
          },
          theta0, surr0, full_step, expected_rate, ls);
      model_.set_params(r.x);
      st.step_accepted = r.accepted;
      st.step_fraction = r.step_fraction;
      st.kl = r.kl;
      st.surrogate_gain = r.improvement;
    } else {
      model_.set_params(theta0);
    }
  }

  // ---- value fit, then the normaliser learns this batch (for the next one) ----
  vf_.fit(xv, returns);
  if (settings_.normalize_observations) {
    obs_stats_.update(obs.cast<double>());
    normalizer_ = obs_stats_.normalizer();
  }

  // ---- statistics ----
  total_steps_ += n;
  st.total_steps = total_steps_;
  double ret_sum = 0, len_sum = 0;
  for (const EpisodeSpan& ep : episodes) {
    if (ep.cut) continue;
    ++st.episodes;
    ret_sum += ep.env_return;
    len_sum += static_cast<double>(ep.length);
  }
  if (st.episodes > 0) {
    st.mean_return = ret_sum / st.episodes;
    st.mean_length = len_sum / st.episodes;
  } else {
    st.mean_return = std::numeric_limits<double>::quiet_NaN();
  }
  st.mean_reward = std::accumulate(rewards.begin(), rewards.end(), 0.0) / static_cast<double>(n);
  ++iteration_;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return st;
}

// ---- checkpoints ----

namespace {

std::vector<double> to_vec(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

Eigen::VectorXd read_vec(DqnCheckpointReader& r, const std::string& name, Eigen::Index n) {
  const std::vector<double> v = r.doubles(name);
  require(static_cast<Eigen::Index>(v.size()) == n, "{}: {} has {} values, this run needs {}",
          r.where(), name, v.size(), n);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), n);
}

}  // namespace

void TrpoValueFunction::write_state(DqnCheckpointWriter& w, const std::string& p) const {
  w.doubles(p + "_params", to_vec(net_.params()));
  w.doubles(p + "_adam_m", to_vec(adam_.m()));
  w.doubles(p + "_adam_v", to_vec(adam_.v()));
  w.ints(p + "_adam_steps", {adam_.steps()});
  w.ints(p + "_rng", rng_words(rng_.state()));
  w.doubles(p + "_scale", {mu_, sigma_});
}

void TrpoValueFunction::read_state(DqnCheckpointReader& r, const std::string& p) {
  const Eigen::Index n = net_.num_params();
  net_.params() = read_vec(r, p + "_params", n);
  const Eigen::VectorXd m = read_vec(r, p + "_adam_m", n), v = read_vec(r, p + "_adam_v", n);
  adam_.restore(m, v, r.ints(p + "_adam_steps", 1)[0]);
  rng_.set_state(rng_from_words(r.ints(p + "_rng", 6)));
  const Eigen::VectorXd scale = read_vec(r, p + "_scale", 2);
  mu_ = scale[0];
  sigma_ = scale[1];
}

void TrpoTrainer::write_state(DqnCheckpointWriter& w) const {
  w.doubles("trpo_policy_params", to_vec(model_.params()));
  vf_.write_state(w, "trpo_vf");
  w.ints("trpo_obs_count", {obs_stats_.count()});
  w.doubles("trpo_obs_mean", to_vec(obs_stats_.mean()));
  w.doubles("trpo_obs_m2", to_vec(obs_stats_.m2()));
  w.ints("trpo_action_rng", rng_words(action_rng_.state()));
  w.ints("trpo_counters", {static_cast<int64_t>(episodes_started_), iteration_, total_steps_});
}

void TrpoTrainer::read_state(DqnCheckpointReader& r) {
  model_.set_params(read_vec(r, "trpo_policy_params", model_.num_params()));
  vf_.read_state(r, "trpo_vf");
  const int64_t count = r.ints("trpo_obs_count", 1)[0];
  const Eigen::Index d = obs_stats_.mean().size();
  obs_stats_.restore(count, read_vec(r, "trpo_obs_mean", d), read_vec(r, "trpo_obs_m2", d));
  // The normaliser is a function of the statistics (set after each update).
  if (settings_.normalize_observations && count > 0)
    normalizer_ = obs_stats_.normalizer();
  else
    normalizer_.reset();
  action_rng_.set_state(rng_from_words(r.ints("trpo_action_rng", 6)));
  const std::vector<int64_t> c = r.ints("trpo_counters", 3);
  episodes_started_ = static_cast<uint64_t>(c[0]);
  iteration_ = static_cast<int>(c[1]);
  total_steps_ = c[2];
}

}  // namespace batchirl::rl
