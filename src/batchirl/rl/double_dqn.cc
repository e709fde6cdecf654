#include "batchirl/rl/double_dqn.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/progress.h"
#include "batchirl/data/h5_util.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/rl/rollout.h"
#include "batchirl/nn/losses.h"

namespace batchirl::rl {

// ---------------------------------------------------------------------------------------------
// Settings

void DqnSettings::validate() const {
  auto positive = [](bool ok, const char* field) {
    require(ok, "dqn settings: {} must be positive", field);
  };
  require(!hidden.empty(), "dqn settings: hidden must list at least one layer width");
  for (int h : hidden) positive(h > 0, "every hidden width");
  positive(lr > 0, "lr");
  positive(adam_eps > 0, "adam_eps");
  positive(batch_size > 0, "batch_size");
  require(gamma >= 0 && gamma <= 1, "dqn settings: gamma must be in [0, 1], got {}", gamma);
  positive(huber_delta > 0, "huber_delta");
  positive(grad_clip_norm > 0, "grad_clip_norm");
  require(tau > 0 && tau <= 1, "dqn settings: tau must be in (0, 1], got {}", tau);
  require(per_alpha >= 0, "dqn settings: per_alpha must be >= 0");
  require(per_beta0 >= 0 && per_beta0 <= 1, "dqn settings: per_beta0 must be in [0, 1]");
  positive(per_eps > 0, "per_eps");
  positive(buffer_capacity > 0, "buffer_capacity");
  positive(max_steps > 0, "max_steps");
  require(learning_starts >= 0, "dqn settings: learning_starts must be >= 0");
  positive(train_every > 0, "train_every");
  positive(gradient_steps > 0, "gradient_steps");
  require(eps_start >= 0 && eps_start <= 1 && eps_end >= 0 && eps_end <= 1,
          "dqn settings: eps_start and eps_end must be in [0, 1]");
  require(eps_fraction >= 0 && eps_fraction <= 1, "dqn settings: eps_fraction must be in [0, 1]");
  require(eval_every >= 0, "dqn settings: eval_every must be >= 0");
  positive(eval_episodes > 0, "eval_episodes");
  positive(confirm_episodes > 0, "confirm_episodes");
  positive(max_iterations > 0, "max_iterations");
  require(val_loss_target >= 0, "dqn settings: val_loss_target must be >= 0");
  positive(val_check_every > 0, "val_check_every");
  positive(val_max_transitions > 0, "val_max_transitions");
  require(bcq_threshold >= 0 && bcq_threshold <= 1,
          "dqn settings: bcq_threshold must be in [0, 1], got {}", bcq_threshold);
  require(checkpoint_every >= 0, "dqn settings: checkpoint_every must be >= 0");
}

namespace {
// The run-time part of validation (a settings file has no path; the driver sets it).
void validate_for_run(const DqnSettings& s) {
  s.validate();
  require(s.checkpoint_every == 0 || !s.checkpoint_path.empty(),
          "dqn settings: checkpoint_every > 0 needs a checkpoint_path");
}
}  // namespace

namespace {

// One row per field: its name and how it moves between the struct and JSON.
template <typename F>
void for_each_field(DqnSettings& s, F&& f) {
  f("hidden", s.hidden);
  f("lr", s.lr);
  f("adam_eps", s.adam_eps);
  f("batch_size", s.batch_size);
  f("gamma", s.gamma);
  f("huber_delta", s.huber_delta);
  f("grad_clip_norm", s.grad_clip_norm);
  f("tau", s.tau);
  f("prioritized", s.prioritized);
  f("per_alpha", s.per_alpha);
  f("per_beta0", s.per_beta0);
  f("per_eps", s.per_eps);
  f("buffer_capacity", s.buffer_capacity);
  f("max_steps", s.max_steps);
  f("learning_starts", s.learning_starts);
  f("train_every", s.train_every);
  f("gradient_steps", s.gradient_steps);
  f("eps_start", s.eps_start);
  f("eps_end", s.eps_end);
  f("eps_fraction", s.eps_fraction);
  f("normalize_observations", s.normalize_observations);
  f("eval_every", s.eval_every);
  f("eval_episodes", s.eval_episodes);
  f("confirm_episodes", s.confirm_episodes);
  f("target_return", s.target_return);
  f("max_iterations", s.max_iterations);
  f("val_loss_target", s.val_loss_target);
  f("val_check_every", s.val_check_every);
  f("val_max_transitions", s.val_max_transitions);
  f("offline_normalize", s.offline_normalize);
  f("bcq_threshold", s.bcq_threshold);
  f("seed", s.seed);
  f("checkpoint_every", s.checkpoint_every);
}

template <typename T>
void read_field(const nlohmann::json& v, T& out, std::string_view where, const char* key) {
  using json = nlohmann::json;
  auto bad = [&](const char* what) { fail("{}: {}: expected {}", where, key, what); };
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) bad("true or false");
    out = v.get<bool>();
  } else if constexpr (std::is_same_v<T, double>) {
    if (v.is_null()) {
      out = std::numeric_limits<double>::quiet_NaN();  // JSON has no NaN
    } else {
      if (!v.is_number()) bad("a number");
      out = v.get<double>();
    }
  } else if constexpr (std::is_same_v<T, uint64_t>) {
    if (!v.is_number_integer() ||
        (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() < 0))
      bad("a non-negative integer");
    out = v.get<uint64_t>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) bad("an integer");
    const int64_t x = v.get<int64_t>();
    if (x < static_cast<int64_t>(std::numeric_limits<T>::min()) ||
        x > static_cast<int64_t>(std::numeric_limits<T>::max()))
      bad("an integer in range");
    out = static_cast<T>(x);
  } else {
    static_assert(std::is_same_v<T, std::vector<int>>);
    if (!v.is_array()) bad("an array of integers");
    out.clear();
    for (const json& e : v) {
      if (!e.is_number_integer()) bad("an array of integers");
      out.push_back(e.get<int>());
    }
  }
}

}  // namespace

nlohmann::json to_json(const DqnSettings& s) {
  nlohmann::json j = nlohmann::json::object();
  DqnSettings copy = s;
  for_each_field(copy, [&](const char* key, auto& v) {
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, double>) {
      if (std::isnan(v)) {
        j[key] = nullptr;
        return;
      }
    }
    j[key] = v;
  });
  return j;
}

DqnSettings dqn_settings_from_json(const nlohmann::json& j, const DqnSettings& base,
                                   std::string_view where) {
  require(j.is_object(), "{}: expected a table of settings", where);
  DqnSettings s = base;
  std::vector<std::string> known;
  for_each_field(s, [&](const char* key, auto&) { known.emplace_back(key); });
  for (const auto& [key, value] : j.items()) {
    if (std::find(known.begin(), known.end(), key) == known.end())
      fail("{}: unknown setting '{}'", where, key);
  }
  for_each_field(s, [&](const char* key, auto& v) {
    if (j.contains(key)) read_field(j.at(key), v, where, key);
  });
  s.validate();
  return s;
}

DqnSettings load_dqn_settings_toml(const std::filesystem::path& path, const DqnSettings& base) {
  const std::string text = read_text_file(path);
  toml::table table;
  try {
    table = toml::parse(text, path.string());
  } catch (const toml::parse_error& e) {
    fail("{}: line {}: {}", path.string(), e.source().begin.line, e.description());
  }
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, node] : table) {
    const std::string key(k.str());
    const std::string where =
        fmt::format("{}: line {}: {}", path.string(), node.source().begin.line, key);
    if (auto v = node.as_integer()) {
      j[key] = v->get();
    } else if (auto f = node.as_floating_point()) {
      j[key] = f->get();
    } else if (auto b = node.as_boolean()) {
      j[key] = b->get();
    } else if (auto a = node.as_array()) {
      nlohmann::json arr = nlohmann::json::array();
      for (const auto& e : *a) {
        auto i = e.as_integer();
        require(i != nullptr, "{}: expected an array of integers", where);
        arr.push_back(i->get());
      }
      j[key] = arr;
    } else {
      fail("{}: unsupported value type", where);
    }
  }
  return dqn_settings_from_json(j, base, path.string());
}

std::string dqn_settings_to_toml(const DqnSettings& s) {
  toml::table t;
  const nlohmann::json j = to_json(s);  // named: items() must not outlive a temporary
  for (const auto& [key, v] : j.items()) {
    if (v.is_null()) {
      t.insert(key, std::numeric_limits<double>::quiet_NaN());
    } else if (v.is_boolean()) {
      t.insert(key, v.get<bool>());
    } else if (v.is_number_integer()) {
      t.insert(key, v.get<int64_t>());
    } else if (v.is_number()) {
      t.insert(key, v.get<double>());
    } else {
      toml::array a;
      for (const auto& e : v) a.push_back(e.get<int64_t>());
      t.insert(key, std::move(a));
    }
  }
  std::ostringstream out;
  out << t << "\n";
  return out.str();
}

// ---------------------------------------------------------------------------------------------
// Network, targets, policy

nn::Architecture q_architecture(int obs_dim, int num_actions, const std::vector<int>& hidden) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  // Head gain 1 (not the 0.01 of a policy head): Q-values must reach returns of order 100 quickly.
  arch.parts.push_back(nn::mlp_part("q", hidden, num_actions, nn::Activation::kTanh, 1.0));
  arch.validate("q network");
  return arch;
}

void double_dqn_targets(const RowMatrixF& q_online_next, const RowMatrixF& q_target_next,
                        std::span<const float> rewards, std::span<const uint8_t> terminated,
                        double gamma, Eigen::VectorXf& targets) {
  const Eigen::Index n = q_online_next.rows();
  require(q_target_next.rows() == n && q_target_next.cols() == q_online_next.cols() &&
              static_cast<Eigen::Index>(rewards.size()) == n &&
              static_cast<Eigen::Index>(terminated.size()) == n,
          "double_dqn_targets: mismatched batch sizes");
  targets.resize(n);
  const float g = static_cast<float>(gamma);
  for (Eigen::Index b = 0; b < n; ++b) {
    // The online network picks a', the target network values it (van Hasselt et al. 2016).
    Eigen::Index best = 0;
    for (Eigen::Index a = 1; a < q_online_next.cols(); ++a)
      if (q_online_next(b, a) > q_online_next(b, best)) best = a;
    const float bootstrap = terminated[b] ? 0.0f : g * q_target_next(b, best);
    targets[b] = rewards[b] + bootstrap;
  }
}

QPolicy::QPolicy(nn::Network<float> network, std::optional<nn::Normalizer> normalizer)
    : network_(std::move(network)), normalizer_(std::move(normalizer)) {
  const nn::Architecture& arch = network_.architecture();
  require(arch.parts.size() == 1 && arch.parts[0].name == "q" && arch.parts[0].source.empty() &&
              arch.parts[0].extra_dim == 0 && arch.vectors.empty(),
          "q policy: the network must have exactly one part 'q' on the network input");
  obs_dim_ = arch.input_dim;
  num_actions_ = network_.output_dim(0);
  if (normalizer_)
    require(normalizer_->mean.size() == obs_dim_ && normalizer_->std.size() == obs_dim_,
            "q policy: normaliser has {} entries, network input {}", normalizer_->mean.size(),
            obs_dim_);
}

void QPolicy::q_values(const RowMatrixF& obs, RowMatrixF& q) const {
  require(obs.cols() == obs_dim_, "q policy: observations have {} columns, need {}", obs.cols(),
          obs_dim_);
  if (normalizer_) {
    RowMatrixF x = obs;
    normalizer_->apply(x);
    q = network_.predict(0, x);
  } else {
    q = network_.predict(0, obs);
  }
}

void QPolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  RowMatrixF q;
  q_values(obs, q);
  std::vector<int> best;
  nn::argmax_rows(q, best);
  probs.setZero(obs.rows(), num_actions_);
  for (Eigen::Index b = 0; b < obs.rows(); ++b) probs(b, best[b]) = 1.0f;
}

void QPolicy::action_scores(const RowMatrixF& obs, RowMatrixF& scores) const {
  q_values(obs, scores);
}

void QPolicy::save(const std::filesystem::path& path, const std::string& metadata) const {
  nn::save_model(path, network_, nn::ModelExtras{normalizer_, metadata});
}

std::shared_ptr<QPolicy> QPolicy::load(const std::filesystem::path& path) {
  nn::LoadedModel<float> m = nn::load_model<float>(path);
  try {
    return std::make_shared<QPolicy>(std::move(m.network), std::move(m.extras.normalizer));
  } catch (const Error& e) {
    fail("{}: not a Q-network model: {}", path.string(), e.what());
  }
}

void support_penalty(const Policy& behavior, const RowMatrixF& obs, double threshold,
                     RowMatrixF& penalty) {
  RowMatrixF probs;
  behavior.probabilities(obs, probs);
  penalty.setZero(obs.rows(), probs.cols());
  for (Eigen::Index i = 0; i < probs.rows(); ++i) {
    const float cut = static_cast<float>(threshold) * probs.row(i).maxCoeff();
    for (Eigen::Index a = 0; a < probs.cols(); ++a)
      if (probs(i, a) < cut) penalty(i, a) = -1e9f;
  }
}

SupportConstrainedPolicy::SupportConstrainedPolicy(std::shared_ptr<const QPolicy> q,
                                                   std::shared_ptr<const Policy> behavior,
                                                   double threshold)
    : q_(std::move(q)), behavior_(std::move(behavior)), threshold_(threshold) {
  require(q_ && behavior_, "support-constrained policy: needs a Q-policy and a behaviour policy");
  require(q_->obs_dim() == behavior_->obs_dim() && q_->num_actions() == behavior_->num_actions(),
          "support-constrained policy: the Q-policy and the behaviour policy disagree on dims");
  require(threshold_ > 0 && threshold_ <= 1,
          "support-constrained policy: threshold must be in (0, 1], got {}", threshold_);
}

void SupportConstrainedPolicy::action_scores(const RowMatrixF& obs, RowMatrixF& scores) const {
  q_->q_values(obs, scores);
  RowMatrixF penalty;
  support_penalty(*behavior_, obs, threshold_, penalty);
  scores += penalty;
}

void SupportConstrainedPolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  RowMatrixF scores;
  action_scores(obs, scores);
  probs.setZero(obs.rows(), scores.cols());
  for (Eigen::Index i = 0; i < scores.rows(); ++i) {
    Eigen::Index best = 0;
    for (Eigen::Index a = 1; a < scores.cols(); ++a)
      if (scores(i, a) > scores(i, best)) best = a;
    probs(i, best) = 1.0f;
  }
}

nn::Normalizer box_normalizer(const EnvSpec& spec) {
  nn::Normalizer n;
  n.mean = Eigen::VectorXd::Zero(spec.obs_dim);
  n.std = Eigen::VectorXd::Ones(spec.obs_dim);
  for (int d = 0; d < spec.obs_dim && d < static_cast<int>(spec.obs_low.size()); ++d) {
    const double lo = spec.obs_low[d], hi = spec.obs_high[d];
    if (std::isfinite(lo) && std::isfinite(hi) && hi > lo) {
      n.mean[d] = 0.5 * (lo + hi);
      n.std[d] = 0.5 * (hi - lo);
    }
  }
  return n;
}

// ---------------------------------------------------------------------------------------------
// The shared update

struct UpdateWorkspace {
  RowMatrixF s, s2;
  std::vector<int> a;
  std::vector<float> r;
  std::vector<uint8_t> term;
  Eigen::VectorXf w, y, td;
  RowMatrixF q_next_online, dq;
  RowMatrixF
      next_penalty;  // batch x |A|: 0 or -1e9 per action at s' (support constraint), or empty
  std::vector<double> td_d;

  void resize(int batch, int obs_dim) {
    s.resize(batch, obs_dim);
    s2.resize(batch, obs_dim);
    a.resize(batch);
    r.resize(batch);
    term.resize(batch);
    w.resize(batch);
    td_d.resize(batch);
  }
};

namespace {

// One Double DQN gradient step on the batch in ws; returns the weighted Huber loss and leaves the
// TD errors in ws.td_d (for PER priorities).
double dqn_update(nn::Network<float>& online, nn::Network<float>& target, nn::Adam<float>& adam,
                  const DqnSettings& s, UpdateWorkspace& ws) {
  ws.q_next_online = online.forward(0, ws.s2);
  if (ws.next_penalty.rows() > 0) ws.q_next_online += ws.next_penalty;
  const RowMatrixF& q_next_target = target.forward(0, ws.s2);
  double_dqn_targets(ws.q_next_online, q_next_target, ws.r, ws.term, s.gamma, ws.y);
  const RowMatrixF& q = online.forward(0, ws.s);
  const double loss = nn::huber_selected<float>(q, ws.a, ws.y, ws.w, ws.dq, ws.td, s.huber_delta);
  online.zero_grad();
  online.backward(0, ws.dq);
  nn::clip_grad_norm(online.grads(), s.grad_clip_norm);
  adam.step(online.params(), online.grads());
  nn::polyak_update(target.params(), online.params(), s.tau);
  for (Eigen::Index b = 0; b < ws.td.size(); ++b) ws.td_d[b] = ws.td[b];
  return loss;
}

// Copies the sampled transitions (and, when given, their s' support penalties) into the batch.
void fill_batch(const ReplaySample& sample, const RowMatrixF& obs, const RowMatrixF& next_obs,
                const std::vector<int>& actions, const std::vector<float>& rewards,
                const std::vector<uint8_t>& terminated, const RowMatrixF& next_penalty,
                UpdateWorkspace& ws) {
  for (std::size_t b = 0; b < sample.slots.size(); ++b) {
    const auto i = static_cast<Eigen::Index>(sample.slots[b]);
    const auto r = static_cast<Eigen::Index>(b);
    ws.s.row(r) = obs.row(i);
    ws.s2.row(r) = next_obs.row(i);
    ws.a[b] = actions[i];
    ws.r[b] = rewards[i];
    ws.term[b] = terminated[i];
    ws.w[r] = static_cast<float>(sample.weights[r]);
    if (next_penalty.rows() > 0) ws.next_penalty.row(r) = next_penalty.row(i);
  }
}

std::unique_ptr<Replay> make_replay(const DqnSettings& s, std::size_t capacity, int64_t steps) {
  const uint64_t seed = s.seed + 17;  // its own stream, apart from init and ε draws
  if (!s.prioritized) return std::make_unique<UniformReplay>(capacity, seed);
  PrioritizedReplaySettings ps;
  ps.alpha = s.per_alpha;
  ps.eps = s.per_eps;
  ps.beta = LinearSchedule{s.per_beta0, 1.0, steps};
  return std::make_unique<PrioritizedReplay>(capacity, seed, ps);
}

nn::AdamSettings adam_settings(const DqnSettings& s) {
  nn::AdamSettings a;
  a.lr = s.lr;
  a.eps = s.adam_eps;
  return a;
}

// Settings that must agree between a checkpoint and the run resuming it (the run length and the
// checkpoint cadence may change).
nlohmann::json resumable_settings(const DqnSettings& s) {
  nlohmann::json j = to_json(s);
  for (const char* k : {"max_steps", "max_iterations", "checkpoint_every"}) j.erase(k);
  return j;
}

// --- checkpoint file helpers (HDF5; uint64 words stored bit-for-bit as int64) ---------------

constexpr const char* kCheckpointFormat = "batchirl-dqn-checkpoint";

class CheckpointWriter {
 public:
  explicit CheckpointWriter(const std::filesystem::path& path)
      : file_(path.string(), H5F_ACC_TRUNC) {}
  H5::Group& root() { return root_; }
  void floats(const std::string& name, const float* data, std::vector<hsize_t> dims) {
    h5::write_floats(root_, name, data, dims, {});
  }
  void vecf(const std::string& name, const Eigen::VectorXf& v) {
    floats(name, v.data(), {static_cast<hsize_t>(v.size())});
  }
  void mat(const std::string& name, const RowMatrixF& m, Eigen::Index rows) {
    floats(name, m.data(), {static_cast<hsize_t>(rows), static_cast<hsize_t>(m.cols())});
  }
  void doubles(const std::string& name, const std::vector<double>& v) {
    h5::write_doubles(root_, name, v.data(), {static_cast<hsize_t>(v.size())}, {});
  }
  void ints(const std::string& name, const std::vector<int64_t>& v) {
    h5::write_int64s(root_, name, v.data(), {static_cast<hsize_t>(v.size())}, {});
  }
  void text(const std::string& name, const std::string& s) { h5::write_string(root_, name, s); }

 private:
  H5::H5File file_;
  H5::Group root_ = file_.openGroup("/");
};

class CheckpointReader {
 public:
  CheckpointReader(const std::filesystem::path& path, const char* mode)
      : where_(path.string()), file_(h5::open_for_reading(path)), root_(file_.openGroup("/")) {
    const std::string format = text("format");
    require(format == kCheckpointFormat, "{}: not a DQN checkpoint (format '{}')", where_, format);
    const std::string m = text("mode");
    require(m == mode, "{}: a {} checkpoint, expected {}", where_, m, mode);
  }
  std::string text(const std::string& name) { return h5::read_string(root_, name, where_); }
  std::vector<float> floats(const std::string& name, std::vector<hsize_t> dims) {
    h5::Array<float> a = h5::read_numeric<float>(root_, name, where_);
    require(a.dims == dims, "{}: {}: unexpected shape", where_, name);
    return std::move(a.values);
  }
  void vecf(const std::string& name, Eigen::VectorXf& v, Eigen::Index n) {
    std::vector<float> x = floats(name, {static_cast<hsize_t>(n)});
    v = Eigen::Map<Eigen::VectorXf>(x.data(), n);
  }
  void mat(const std::string& name, RowMatrixF& m, Eigen::Index rows) {
    std::vector<float> x =
        floats(name, {static_cast<hsize_t>(rows), static_cast<hsize_t>(m.cols())});
    std::copy(x.begin(), x.end(), m.data());
  }
  std::vector<double> doubles(const std::string& name) {
    h5::Array<double> a = h5::read_numeric<double>(root_, name, where_);
    require(a.dims.size() == 1, "{}: {}: expected a vector", where_, name);
    return std::move(a.values);
  }
  std::vector<int64_t> ints(const std::string& name, std::size_t n) {
    h5::Array<int64_t> a = h5::read_numeric<int64_t>(root_, name, where_);
    require(a.dims.size() == 1 && a.values.size() == n, "{}: {}: expected {} integers", where_,
            name, n);
    return std::move(a.values);
  }
  const std::string& where() const { return where_; }

 private:
  std::string where_;
  H5::H5File file_;
  H5::Group root_;
};

std::vector<int64_t> rng_words(const Pcg64::State& s) {
  return {std::bit_cast<int64_t>(s.state_hi), std::bit_cast<int64_t>(s.state_lo),
          std::bit_cast<int64_t>(s.inc_hi),   std::bit_cast<int64_t>(s.inc_lo),
          s.has_spare_normal ? 1 : 0,         std::bit_cast<int64_t>(s.spare_normal)};
}

Pcg64::State rng_from_words(const std::vector<int64_t>& w) {
  return Pcg64::State{std::bit_cast<uint64_t>(w[0]),
                      std::bit_cast<uint64_t>(w[1]),
                      std::bit_cast<uint64_t>(w[2]),
                      std::bit_cast<uint64_t>(w[3]),
                      w[4] != 0,
                      std::bit_cast<double>(w[5])};
}

void write_networks(CheckpointWriter& w, const nn::Network<float>& online,
                    const nn::Network<float>& target, const nn::Adam<float>& adam) {
  w.vecf("online", online.params());
  w.vecf("target", target.params());
  w.vecf("adam_m", adam.m());
  w.vecf("adam_v", adam.v());
  w.ints("adam_t", {adam.steps()});
}

void read_networks(CheckpointReader& r, nn::Network<float>& online, nn::Network<float>& target,
                   nn::Adam<float>& adam) {
  const Eigen::Index n = online.num_params();
  r.vecf("online", online.params(), n);
  r.vecf("target", target.params(), n);
  Eigen::VectorXf m, v;
  r.vecf("adam_m", m, n);
  r.vecf("adam_v", v, n);
  adam.restore(m, v, r.ints("adam_t", 1)[0]);
}

// Replay state: slot ring position, priorities and RNG (uniform: size instead of priorities).
void write_replay(CheckpointWriter& w, const Replay& replay) {
  if (const auto* per = dynamic_cast<const PrioritizedReplay*>(&replay)) {
    PrioritizedReplay::State st = per->state();
    w.doubles("replay_priorities", st.priorities);
    w.doubles("replay_max_priority", {st.max_priority});
    w.ints("replay_next", {static_cast<int64_t>(st.next)});
    w.ints("replay_rng", rng_words(st.rng));
  } else {
    const auto& uni = dynamic_cast<const UniformReplay&>(replay);
    UniformReplay::State st = uni.state();
    w.ints("replay_size", {static_cast<int64_t>(st.size)});
    w.ints("replay_next", {static_cast<int64_t>(st.next)});
    w.ints("replay_rng", rng_words(st.rng));
  }
}

void read_replay(CheckpointReader& r, Replay& replay) {
  if (auto* per = dynamic_cast<PrioritizedReplay*>(&replay)) {
    PrioritizedReplay::State st;
    st.priorities = r.doubles("replay_priorities");
    const std::vector<double> mp = r.doubles("replay_max_priority");
    require(mp.size() == 1, "{}: replay_max_priority: expected one value", r.where());
    st.max_priority = mp[0];
    st.next = static_cast<std::size_t>(r.ints("replay_next", 1)[0]);
    st.rng = rng_from_words(r.ints("replay_rng", 6));
    per->set_state(st);
  } else {
    auto& uni = dynamic_cast<UniformReplay&>(replay);
    UniformReplay::State st;
    st.size = static_cast<std::size_t>(r.ints("replay_size", 1)[0]);
    st.next = static_cast<std::size_t>(r.ints("replay_next", 1)[0]);
    st.rng = rng_from_words(r.ints("replay_rng", 6));
    uni.set_state(st);
  }
}

void check_settings(CheckpointReader& r, const DqnSettings& s) {
  const nlohmann::json saved = nlohmann::json::parse(r.text("settings"));
  const nlohmann::json now = resumable_settings(s);
  require(saved == now, "{}: checkpoint was written with different settings ({} vs {})", r.where(),
          saved.dump(), now.dump());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Online

OnlineDqn::OnlineDqn(Env& env, const DqnSettings& settings)
    : env_(env),
      s_(settings),
      obs_dim_(env.spec().obs_dim),
      num_actions_(env.spec().num_actions),
      rng_(settings.seed + 1) {
  validate_for_run(s_);
  target_return_ = std::isnan(s_.target_return) ? env.spec().reward_threshold : s_.target_return;
  if (s_.normalize_observations) norm_ = box_normalizer(env.spec());
  const nn::Architecture arch = q_architecture(obs_dim_, num_actions_, s_.hidden);
  online_ = nn::Network<float>(arch, s_.seed);
  target_ = online_;
  adam_ = nn::Adam<float>(adam_settings(s_), online_.num_params());
  const auto cap = static_cast<std::size_t>(s_.buffer_capacity);
  replay_ = make_replay(s_, cap, s_.max_steps);
  ws_ = std::make_unique<UpdateWorkspace>();
  ws_->resize(s_.batch_size, obs_dim_);
  obs_.resize(static_cast<Eigen::Index>(cap), obs_dim_);
  next_obs_.resize(static_cast<Eigen::Index>(cap), obs_dim_);
  actions_.resize(cap);
  rewards_.resize(cap);
  terminated_.resize(cap);
  best_params_ = online_.params();
}

OnlineDqn::~OnlineDqn() = default;

double OnlineDqn::epsilon() const {
  const double horizon = s_.eps_fraction * static_cast<double>(s_.max_steps);
  const double frac = horizon <= 0 ? 1.0 : std::min(1.0, static_cast<double>(steps_) / horizon);
  return s_.eps_start + frac * (s_.eps_end - s_.eps_start);
}

void OnlineDqn::step_once() {
  if (!in_episode_) {
    env_.reset(s_.seed + 1000000ULL + static_cast<uint64_t>(episodes_));
    in_episode_ = true;
    episode_return_ = 0.0;
  }
  RowMatrixF o(1, obs_dim_);
  auto raw = env_.observation();
  for (int i = 0; i < obs_dim_; ++i) o(0, i) = raw[i];
  if (norm_) norm_->apply(o);
  int action;
  if (rng_.uniform() < epsilon()) {
    action = static_cast<int>(rng_.below(static_cast<uint64_t>(num_actions_)));
  } else {
    const RowMatrixF q = online_.predict(0, o);
    action = argmax(std::span<const float>(q.data(), static_cast<std::size_t>(q.cols())));
  }
  const StepResult r = env_.step(action);
  const auto slot = static_cast<Eigen::Index>(replay_->add());
  obs_.row(slot) = o.row(0);
  auto raw2 = env_.observation();
  for (int i = 0; i < obs_dim_; ++i) o(0, i) = raw2[i];
  if (norm_) norm_->apply(o);
  next_obs_.row(slot) = o.row(0);
  actions_[slot] = action;
  rewards_[slot] = static_cast<float>(r.reward);
  terminated_[slot] = r.terminated ? 1 : 0;  // truncation still bootstraps
  ++steps_;
  episode_return_ += r.reward;
  if (r.terminated || r.truncated) {
    in_episode_ = false;
    ++episodes_;
    recent_returns_.push_back(episode_return_);
    if (recent_returns_.size() > 100) recent_returns_.erase(recent_returns_.begin());
  }
}

void OnlineDqn::train_round() {
  UpdateWorkspace& ws = *ws_;
  for (int g = 0; g < s_.gradient_steps; ++g) {
    ReplaySample sample = replay_->sample(static_cast<std::size_t>(s_.batch_size), steps_);
    fill_batch(sample, obs_, next_obs_, actions_, rewards_, terminated_, RowMatrixF(), ws);
    dqn_update(online_, target_, adam_, s_, ws);
    replay_->update_priorities(sample.slots, ws.td_d);
    ++grad_steps_;
  }
}

std::shared_ptr<QPolicy> OnlineDqn::current_policy() const {
  return std::make_shared<QPolicy>(online_, norm_);
}

std::shared_ptr<QPolicy> OnlineDqn::best_policy() const {
  nn::Network<float> net = online_;
  net.params() = best_params_;
  return std::make_shared<QPolicy>(std::move(net), norm_);
}

void OnlineDqn::evaluate() {
  // Evaluation borrows the training env: save its mid-episode state and put it back afterwards.
  const std::vector<double> state(env_.state().begin(), env_.state().end());
  const int elapsed = env_.elapsed_steps();
  const auto policy = current_policy();
  RolloutSettings rs;
  rs.seed = s_.seed + 2000000ULL;
  rs.episodes = s_.eval_episodes;
  ReturnStats quick = rollout_returns(env_, *policy, rs);
  evals_.push_back({steps_, rs.episodes, quick.mean, quick.std});
  double score = quick.mean;
  bool confirmed = false;
  if (quick.mean >= target_return_) {
    rs.episodes = s_.confirm_episodes;
    ReturnStats full = rollout_returns(env_, *policy, rs);
    evals_.push_back({steps_, rs.episodes, full.mean, full.std});
    score = full.mean;
    confirmed = true;
    if (full.mean >= target_return_) solved_ = true;
  }
  // A confirmed (100-episode) score outranks any short one; within a kind, higher wins.
  if ((confirmed && (!best_confirmed_ || score > best_score_)) ||
      (!confirmed && !best_confirmed_ && score > best_score_)) {
    best_score_ = score;
    best_confirmed_ = confirmed;
    best_params_ = online_.params();
  }
  if (in_episode_) env_.set_state(state, elapsed);
}

bool OnlineDqn::run(int64_t until_step) {
  const auto start = std::chrono::steady_clock::now();
  const double wall0 = wall_seconds_;
  const int64_t end = until_step < 0 ? s_.max_steps : std::min(until_step, s_.max_steps);
  Progress progress("dqn " + env_.spec().id, static_cast<uint64_t>(s_.max_steps), s_.quiet);
  auto extra = [&] {
    double mean = 0.0;
    for (double r : recent_returns_) mean += r;
    if (!recent_returns_.empty()) mean /= static_cast<double>(recent_returns_.size());
    std::string e = fmt::format("episodes {} return {:.1f} eps {:.3f}", episodes_, mean, epsilon());
    if (!evals_.empty())
      e += fmt::format(" eval {:.1f} ({} ep)", evals_.back().mean, evals_.back().episodes);
    return e;
  };
  while (!solved_ && steps_ < end) {
    step_once();
    if (steps_ >= s_.learning_starts && steps_ % s_.train_every == 0) train_round();
    if (s_.eval_every > 0 && steps_ % s_.eval_every == 0) evaluate();
    wall_seconds_ =
        wall0 + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (s_.checkpoint_every > 0 && steps_ % s_.checkpoint_every == 0)
      save_checkpoint(s_.checkpoint_path);
    if (steps_ % 1000 == 0) progress.update(static_cast<uint64_t>(steps_), extra());
  }
  progress.finish(extra());
  return solved_;
}

void OnlineDqn::save_checkpoint(const std::filesystem::path& path) const {
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    try {
      CheckpointWriter w(tmp);
      w.text("format", kCheckpointFormat);
      w.text("mode", "online");
      w.text("env", env_.spec().id);
      w.text("settings", resumable_settings(s_).dump());
      write_networks(w, online_, target_, adam_);
      write_replay(w, *replay_);
      const auto n = static_cast<Eigen::Index>(replay_->size());
      w.mat("obs", obs_, n);
      w.mat("next_obs", next_obs_, n);
      std::vector<int64_t> a(actions_.begin(), actions_.begin() + n);
      w.ints("actions", a);
      w.floats("rewards", rewards_.data(), {static_cast<hsize_t>(n)});
      std::vector<int64_t> t(terminated_.begin(), terminated_.begin() + n);
      w.ints("terminated", t);
      w.ints("rng", rng_words(rng_.state()));
      w.ints("counters", {steps_, episodes_, grad_steps_, in_episode_ ? 1 : 0,
                          best_confirmed_ ? 1 : 0, solved_ ? 1 : 0, static_cast<int64_t>(n)});
      w.doubles("scalars", {episode_return_, best_score_, wall_seconds_});
      w.doubles("env_state", std::vector<double>(env_.state().begin(), env_.state().end()));
      w.ints("env_elapsed", {env_.elapsed_steps()});
      w.doubles("recent_returns", recent_returns_);
      w.vecf("best_params", best_params_);
      std::vector<double> ev;
      for (const EvalPoint& e : evals_)
        ev.insert(ev.end(),
                  {static_cast<double>(e.step), static_cast<double>(e.episodes), e.mean, e.std});
      w.doubles("evaluations", ev);
    } catch (const H5::Exception& e) {
      fail("{}: cannot write checkpoint: {}", path.string(), e.getDetailMsg());
    }
  });
}

std::unique_ptr<OnlineDqn> OnlineDqn::resume(Env& env, const DqnSettings& settings,
                                             const std::filesystem::path& checkpoint) {
  auto d = std::make_unique<OnlineDqn>(env, settings);
  h5::quiet();
  try {
    CheckpointReader r(checkpoint, "online");
    require(r.text("env") == env.spec().id, "{}: checkpoint is for {}, not {}", r.where(),
            r.text("env"), env.spec().id);
    check_settings(r, d->s_);
    read_networks(r, d->online_, d->target_, d->adam_);
    read_replay(r, *d->replay_);
    const std::vector<int64_t> c = r.ints("counters", 7);
    const Eigen::Index n = c[6];
    require(n >= 0 && static_cast<std::size_t>(n) == d->replay_->size(),
            "{}: replay holds {} transitions but the buffer {}", r.where(), n, d->replay_->size());
    r.mat("obs", d->obs_, n);
    r.mat("next_obs", d->next_obs_, n);
    const std::vector<int64_t> a = r.ints("actions", static_cast<std::size_t>(n));
    const std::vector<float> rw = r.floats("rewards", {static_cast<hsize_t>(n)});
    const std::vector<int64_t> t = r.ints("terminated", static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) {
      require(a[i] >= 0 && a[i] < d->num_actions_, "{}: actions: {} out of range", r.where(), a[i]);
      d->actions_[i] = static_cast<int>(a[i]);
      d->rewards_[i] = rw[i];
      d->terminated_[i] = t[i] != 0;
    }
    d->rng_.set_state(rng_from_words(r.ints("rng", 6)));
    d->steps_ = c[0];
    d->episodes_ = c[1];
    d->grad_steps_ = c[2];
    d->in_episode_ = c[3] != 0;
    d->best_confirmed_ = c[4] != 0;
    d->solved_ = c[5] != 0;
    const std::vector<double> sc = r.doubles("scalars");
    require(sc.size() == 3, "{}: scalars: expected 3 values", r.where());
    d->episode_return_ = sc[0];
    d->best_score_ = sc[1];
    d->wall_seconds_ = sc[2];
    const std::vector<double> es = r.doubles("env_state");
    const int elapsed = static_cast<int>(r.ints("env_elapsed", 1)[0]);
    if (d->in_episode_) env.set_state(es, elapsed);
    d->recent_returns_ = r.doubles("recent_returns");
    r.vecf("best_params", d->best_params_, d->online_.num_params());
    const std::vector<double> ev = r.doubles("evaluations");
    require(ev.size() % 4 == 0, "{}: evaluations: length not a multiple of 4", r.where());
    for (std::size_t i = 0; i < ev.size(); i += 4)
      d->evals_.push_back(
          {static_cast<int64_t>(ev[i]), static_cast<int>(ev[i + 1]), ev[i + 2], ev[i + 3]});
  } catch (const H5::Exception& e) {
    fail("{}: cannot read checkpoint: {}", checkpoint.string(), e.getDetailMsg());
  }
  return d;
}

// ---------------------------------------------------------------------------------------------
// Offline

RewardFn dataset_rewards() {
  return [](const Dataset& d, std::span<const int64_t> idx, std::span<double> out) {
    for (std::size_t i = 0; i < idx.size(); ++i) out[i] = d.rewards[idx[i]];
  };
}

namespace {

void check_offline_dataset(const Dataset& d, const char* which) {
  require(d.action_kind == ActionKind::kDiscrete, "offline dqn: {} set must have discrete actions",
          which);
  require(d.num_actions > 0, "offline dqn: {} set has no actions (num_actions 0)", which);
}

// Copies the transitions idx of d (normalised), with rewards from the callback.
void gather_transitions(const Dataset& d, const std::vector<int64_t>& idx, const RewardFn& reward,
                        const std::optional<nn::Normalizer>& norm, RowMatrixF& obs,
                        RowMatrixF& next_obs, std::vector<int>& actions,
                        std::vector<float>& rewards, std::vector<uint8_t>& terminated) {
  const auto n = static_cast<Eigen::Index>(idx.size());
  obs.resize(n, d.obs_dim());
  next_obs.resize(n, d.obs_dim());
  actions.resize(n);
  terminated.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    obs.row(i) = d.observations.row(idx[i]);
    next_obs.row(i) = d.next_observations.row(idx[i]);
    actions[i] = d.actions[idx[i]];
    terminated[i] = d.terminated[idx[i]];  // truncated transitions bootstrap
  }
  if (norm) {
    norm->apply(obs);
    norm->apply(next_obs);
  }
  std::vector<double> r(idx.size());
  if (n > 0) reward(d, idx, r);
  rewards.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    require(std::isfinite(r[i]), "offline dqn: reward of transition {} is not finite", idx[i]);
    rewards[i] = static_cast<float>(r[i]);
  }
}

uint64_t fingerprint(const RowMatrixF& obs, const std::vector<int>& actions,
                     const std::vector<float>& rewards) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a
  auto mix = [&](const void* p, std::size_t bytes) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < bytes; ++i) h = (h ^ c[i]) * 1099511628211ULL;
  };
  mix(obs.data(), sizeof(float) * static_cast<std::size_t>(obs.size()));
  mix(actions.data(), sizeof(int) * actions.size());
  mix(rewards.data(), sizeof(float) * rewards.size());
  return h;
}

}  // namespace

OfflineDqn::OfflineDqn(const Dataset& train, const Dataset& validation, const RewardFn& reward,
                       const DqnSettings& settings, std::shared_ptr<const Policy> behavior)
    : s_(settings), behavior_(s_.bcq_threshold > 0 ? std::move(behavior) : nullptr) {
  validate_for_run(s_);
  check_offline_dataset(train, "train");
  require(train.num_transitions() > 0, "offline dqn: the train set is empty");
  require(static_cast<bool>(reward), "offline dqn: no reward function given");
  const bool has_val = validation.num_transitions() > 0;
  if (has_val) {
    check_offline_dataset(validation, "validation");
    require(validation.obs_dim() == train.obs_dim() && validation.num_actions == train.num_actions,
            "offline dqn: validation set ({} obs, {} actions) differs from train ({}, {})",
            validation.obs_dim(), validation.num_actions, train.obs_dim(), train.num_actions);
  }
  if (s_.offline_normalize) {
    const Normalizer fit = Normalizer::fit(train);
    norm_ = nn::make_normalizer(fit.mean, fit.std);
  }
  std::vector<int64_t> idx(static_cast<std::size_t>(train.num_transitions()));
  std::iota(idx.begin(), idx.end(), 0);
  gather_transitions(train, idx, reward, norm_, obs_, next_obs_, actions_, rewards_, terminated_);
  if (has_val) {
    std::vector<int64_t> vidx(static_cast<std::size_t>(validation.num_transitions()));
    std::iota(vidx.begin(), vidx.end(), 0);
    if (static_cast<int64_t>(vidx.size()) > s_.val_max_transitions) {
      Pcg64 pick(s_.seed + 3);
      pick.shuffle(vidx.begin(), vidx.end());
      vidx.resize(static_cast<std::size_t>(s_.val_max_transitions));
      std::sort(vidx.begin(), vidx.end());
    }
    gather_transitions(validation, vidx, reward, norm_, val_obs_, val_next_obs_, val_actions_,
                       val_rewards_, val_terminated_);
    if (s_.bcq_threshold > 0) {
      RowMatrixF raw(static_cast<Eigen::Index>(vidx.size()), validation.obs_dim());
      for (std::size_t k = 0; k < vidx.size(); ++k)
        raw.row(static_cast<Eigen::Index>(k)) = validation.next_observations.row(vidx[k]);
      support_penalty(*behavior_, raw, s_.bcq_threshold, val_next_penalty_);
    }
  }
  if (s_.bcq_threshold > 0) {
    require(behavior_ != nullptr, "offline dqn: bcq_threshold > 0 needs a behaviour policy");
    require(
        behavior_->obs_dim() == train.obs_dim() && behavior_->num_actions() == train.num_actions,
        "offline dqn: the behaviour policy does not fit the data");
    // Behaviour policies take raw observations (they own their normalisation).
    support_penalty(*behavior_, train.next_observations, s_.bcq_threshold, next_penalty_);
  }
  data_fingerprint_ = fingerprint(obs_, actions_, rewards_);
  online_ =
      nn::Network<float>(q_architecture(train.obs_dim(), train.num_actions, s_.hidden), s_.seed);
  target_ = online_;
  adam_ = nn::Adam<float>(adam_settings(s_), online_.num_params());
  replay_ = make_replay(s_, static_cast<std::size_t>(train.num_transitions()), s_.max_iterations);
  replay_->fill();
  ws_ = std::make_unique<UpdateWorkspace>();
  ws_->resize(s_.batch_size, train.obs_dim());
  if (next_penalty_.rows() > 0) ws_->next_penalty.resize(s_.batch_size, train.num_actions);
}

OfflineDqn::~OfflineDqn() = default;

void OfflineDqn::gradient_step() {
  UpdateWorkspace& ws = *ws_;
  ReplaySample sample = replay_->sample(static_cast<std::size_t>(s_.batch_size), iter_);
  fill_batch(sample, obs_, next_obs_, actions_, rewards_, terminated_, next_penalty_, ws);
  dqn_update(online_, target_, adam_, s_, ws);
  replay_->update_priorities(sample.slots, ws.td_d);
  ++iter_;
}

double OfflineDqn::validation_loss() {
  const Eigen::Index n = val_obs_.rows();
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  constexpr Eigen::Index kChunk = 4096;
  double total = 0.0;
  RowMatrixF dq;
  Eigen::VectorXf y, td;
  const Eigen::VectorXf no_weights;
  for (Eigen::Index lo = 0; lo < n; lo += kChunk) {
    const Eigen::Index m = std::min(kChunk, n - lo);
    const RowMatrixF s2 = val_next_obs_.middleRows(lo, m);
    RowMatrixF q_online_next = online_.predict(0, s2);
    if (val_next_penalty_.rows() > 0) q_online_next += val_next_penalty_.middleRows(lo, m);
    const RowMatrixF q_target_next = target_.predict(0, s2);
    double_dqn_targets(q_online_next, q_target_next,
                       std::span<const float>(val_rewards_).subspan(lo, m),
                       std::span<const uint8_t>(val_terminated_).subspan(lo, m), s_.gamma, y);
    const RowMatrixF q = online_.predict(0, val_obs_.middleRows(lo, m));
    total += static_cast<double>(m) *
             nn::huber_selected<float>(q, std::span<const int>(val_actions_).subspan(lo, m), y,
                                       no_weights, dq, td, s_.huber_delta);
  }
  return total / static_cast<double>(n);
}

OfflineResult OfflineDqn::run(int64_t until_iteration) {
  const int64_t end =
      until_iteration < 0 ? s_.max_iterations : std::min(until_iteration, s_.max_iterations);
  Progress progress("offline dqn", static_cast<uint64_t>(s_.max_iterations), s_.quiet);
  auto extra = [&] { return fmt::format("val loss {:.4g}", last_val_loss_); };
  while (!converged_ && iter_ < end) {
    gradient_step();
    if (val_obs_.rows() > 0 && iter_ % s_.val_check_every == 0) {
      last_val_loss_ = validation_loss();
      val_history_.emplace_back(iter_, last_val_loss_);
      if (last_val_loss_ < s_.val_loss_target) converged_ = true;
    }
    if (s_.checkpoint_every > 0 && iter_ % s_.checkpoint_every == 0)
      save_checkpoint(s_.checkpoint_path);
    if (iter_ % 1000 == 0) progress.update(static_cast<uint64_t>(iter_), extra());
  }
  progress.finish(extra());
  OfflineResult res;
  res.policy = std::make_shared<QPolicy>(online_, norm_);
  res.acting = res.policy;
  if (behavior_) {
    res.acting =
        std::make_shared<SupportConstrainedPolicy>(res.policy, behavior_, s_.bcq_threshold);
  }
  res.iterations = iter_;
  res.converged = converged_;
  res.final_val_loss = last_val_loss_;
  res.val_history = val_history_;
  return res;
}

void OfflineDqn::save_checkpoint(const std::filesystem::path& path) const {
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    try {
      CheckpointWriter w(tmp);
      w.text("format", kCheckpointFormat);
      w.text("mode", "offline");
      w.text("settings", resumable_settings(s_).dump());
      w.ints("data_fingerprint", {std::bit_cast<int64_t>(data_fingerprint_)});
      write_networks(w, online_, target_, adam_);
      write_replay(w, *replay_);
      w.ints("counters", {iter_, converged_ ? 1 : 0});
      w.doubles("last_val_loss", {last_val_loss_});
      std::vector<double> h;
      for (const auto& [it, loss] : val_history_)
        h.insert(h.end(), {static_cast<double>(it), loss});
      w.doubles("val_history", h);
    } catch (const H5::Exception& e) {
      fail("{}: cannot write checkpoint: {}", path.string(), e.getDetailMsg());
    }
  });
}

std::unique_ptr<OfflineDqn> OfflineDqn::resume(const Dataset& train, const Dataset& validation,
                                               const RewardFn& reward, const DqnSettings& settings,
                                               const std::filesystem::path& checkpoint,
                                               std::shared_ptr<const Policy> behavior) {
  auto d = std::make_unique<OfflineDqn>(train, validation, reward, settings, std::move(behavior));
  h5::quiet();
  try {
    CheckpointReader r(checkpoint, "offline");
    check_settings(r, d->s_);
    require(std::bit_cast<uint64_t>(r.ints("data_fingerprint", 1)[0]) == d->data_fingerprint_,
            "{}: checkpoint was written for a different train set or reward", r.where());
    read_networks(r, d->online_, d->target_, d->adam_);
    read_replay(r, *d->replay_);
    const std::vector<int64_t> c = r.ints("counters", 2);
    d->iter_ = c[0];
    d->converged_ = c[1] != 0;
    const std::vector<double> lv = r.doubles("last_val_loss");
    require(lv.size() == 1, "{}: last_val_loss: expected one value", r.where());
    d->last_val_loss_ = lv[0];
    const std::vector<double> h = r.doubles("val_history");
    require(h.size() % 2 == 0, "{}: val_history: odd length", r.where());
    for (std::size_t i = 0; i < h.size(); i += 2)
      d->val_history_.emplace_back(static_cast<int64_t>(h[i]), h[i + 1]);
  } catch (const H5::Exception& e) {
    fail("{}: cannot read checkpoint: {}", checkpoint.string(), e.getDetailMsg());
  }
  return d;
}

OfflineResult train_offline(const Dataset& train, const Dataset& validation, const RewardFn& reward,
                            const DqnSettings& settings, std::shared_ptr<const Policy> behavior) {
  OfflineDqn dqn(train, validation, reward, settings, std::move(behavior));
  return dqn.run();
}

}  // namespace batchirl::rl
