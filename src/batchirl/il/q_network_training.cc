#include "batchirl/il/q_network_training.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/core/rng.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/nn/losses.h"

namespace batchirl::il {
using nlohmann::json;

namespace {

RowMatrixF starts_of(const Dataset& d) {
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

void check_q_training_data(const Dataset& d, const std::string& who, const char* which,
                           bool needs_next) {
  require(d.action_kind == ActionKind::kDiscrete && d.num_actions > 0,
          "{}: the {} split must have discrete actions", who, which);
  require(d.num_transitions() > 0, "{}: the {} split is empty", who, which);
  if (needs_next) require_next_observations(d, fmt::format("{} (its {} split)", who, which));
}

}  // namespace

nn::Architecture elu_q_architecture(const std::vector<int>& hidden, int obs_dim, int num_actions,
                                    const std::string& who) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  arch.parts.push_back(nn::mlp_part("q", hidden, num_actions, nn::Activation::kElu, 1.0));
  arch.validate(who);
  return arch;
}

void validate(const QTrainingSpec& s) {
  require(!s.hidden.empty(), "hidden: needs at least one layer");
  for (int h : s.hidden) require(h > 0, "hidden: widths must be > 0, got {}", h);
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
  require(s.target_update_every >= 0, "target_update_every: must be >= 0, got {}",
          s.target_update_every);
}

json history_to_json(const QTrainingHistory& h) {
  json j = {{"steps", h.steps},
            {"train_loss", numbers_json(h.train_loss)},
            {"val_loss", numbers_json(h.val_loss)},
            {"val_top1", numbers_json(h.val_top1)},
            {"steps_run", h.steps_run}};
  if (h.selected())  // written only when used, so batch runs' files are as they were
    j["online_selection"] = selection_to_json(h.selection);
  return j;
}

QTrainingHistory history_from_json(const json& j, const std::string& where) {
  QTrainingHistory h;
  try {
    h.steps = j.at("steps").get<std::vector<int64_t>>();
    h.train_loss = numbers_from(j.at("train_loss"));
    h.val_loss = numbers_from(j.at("val_loss"));
    h.val_top1 = numbers_from(j.at("val_top1"));
    h.steps_run = j.at("steps_run").get<int64_t>();
    if (j.contains("online_selection"))
      h.selection = selection_from_json(j.at("online_selection"), where + ": history");
  } catch (const json::exception&) {
    fail("{}: history: malformed", where);
  }
  return h;
}

RowMatrixF normalised_observations(const nn::Normalizer& norm, const RowMatrixF& obs, int obs_dim,
                                   const std::string& who) {
  require(obs.cols() == obs_dim, "{}: observations have {} columns, need {}", who, obs.cols(),
          obs_dim);
  RowMatrixF x = obs;
  norm.apply(x);
  return x;
}

void save_q_network(const std::filesystem::path& path, const nn::Network<float>& network,
                    const nn::Normalizer& normalizer, const json& meta) {
  nn::save_model(path, network, nn::ModelExtras{normalizer, meta.dump()});
}

LoadedQNetwork load_q_network(const std::filesystem::path& path, const std::string& kind) {
  nn::LoadedModel<float> loaded = nn::load_model<float>(path);
  const std::string where = path.string() + ": metadata";
  LoadedQNetwork m;
  try {
    m.meta = json::parse(loaded.extras.metadata);
  } catch (const json::exception&) {
    fail("{}: not JSON", where);
  }
  require(m.meta.is_object() && m.meta.value("kind", "") == kind, "{}: kind: not \"{}\"", where,
          kind);
  require(loaded.extras.normalizer.has_value(), "{}: normalizer: missing", path.string());
  m.network = std::move(loaded.network);
  m.normalizer = *loaded.extras.normalizer;
  const nn::Architecture& arch = m.network.architecture();
  require(arch.parts.size() == 1 && arch.parts[0].name == "q" && arch.parts[0].source.empty(),
          "{}: architecture: not a Q-network (one part \"q\")", path.string());
  m.obs_dim = arch.input_dim;
  m.num_actions = m.network.output_dim(0);
  require(m.normalizer.mean.size() == m.obs_dim, "{}: normalizer: {} entries, input {}",
          path.string(), m.normalizer.mean.size(), m.obs_dim);
  return m;
}

TrainedQNetwork train_q_network(const Split& split, const QTrainingSpec& spec,
                                const nn::Architecture& arch, const QLoss& loss, uint64_t seed,
                                const std::function<void(const QTrainingHistory&)>& progress,
                                const QSelection& selection) {
  const std::string& who = spec.who;
  require(selection.every >= 0, "{}: online selection every {}: must be >= 0", who,
          selection.every);
  require(selection.every == 0 || selection.score, "{}: online selection without a scorer", who);
  const Dataset& train = split.train;
  const Dataset& val = split.validation;
  check_q_training_data(train, who, "train", spec.needs_next);
  check_q_training_data(val, who, "validation", spec.needs_next);
  require(val.obs_dim() == train.obs_dim() && val.num_actions == train.num_actions,
          "{}: train and validation splits disagree on dimensions", who);
  const int obs_dim = train.obs_dim();

  TrainedQNetwork m;
  const Normalizer fitted = spec.normalize ? Normalizer::fit(train) : Normalizer::identity(obs_dim);
  m.normalizer =
      nn::make_normalizer(fitted.mean, fitted.std, spec.normalize ? spec.normalizer_clip : 0.0);
  auto norm = [&](const RowMatrixF& obs) {
    return normalised_observations(m.normalizer, obs, obs_dim, who);
  };
  const RowMatrixF none(0, obs_dim);
  const RowMatrixF x = norm(train.observations),
                   xn = spec.needs_next ? norm(train.next_observations) : none;
  const RowMatrixF x0 = spec.needs_starts ? norm(starts_of(train)) : RowMatrixF(0, obs_dim);
  const std::vector<float> nd = not_done_of(train);
  const RowMatrixF vx = norm(val.observations),
                   vxn = spec.needs_next ? norm(val.next_observations) : none;
  const RowMatrixF vx0 = spec.needs_starts ? norm(starts_of(val)) : RowMatrixF(0, obs_dim);
  const std::vector<float> vnd = not_done_of(val);
  const std::vector<int> vact(val.actions.begin(), val.actions.end());

  Pcg64 rng(seed);
  m.network = nn::Network<float>(arch, rng);
  const bool use_target = spec.target_update_every > 0;
  nn::Network<float> target;
  if (use_target) target = m.network;
  nn::Adam<float> adam(spec.adam, m.network.num_params());

  const std::size_t n = static_cast<std::size_t>(train.num_transitions());
  const std::size_t bsz = std::min(n, static_cast<std::size_t>(spec.batch_size));
  const std::size_t n0 = static_cast<std::size_t>(x0.rows());
  const std::size_t b0 = std::min(n0, static_cast<std::size_t>(spec.batch_size));
  std::vector<int64_t> idx(n), idx0(n0);
  std::iota(idx.begin(), idx.end(), 0);
  std::iota(idx0.begin(), idx0.end(), 0);
  RowMatrixF xb(bsz, obs_dim), xnb(spec.needs_next ? bsz : 0, obs_dim), x0b(b0, obs_dim);
  std::vector<int> ab(bsz);
  std::vector<float> ndb(bsz);

  double loss_sum = 0;
  int64_t loss_count = 0;
  auto evaluate_now = [&](int64_t step) {
    const double val_loss =
        loss(m.network, QBatch{vx, vact, vxn, vnd, vx0}, use_target ? &target : nullptr, false);
    const RowMatrixF q = m.network.predict(0, vx);
    std::vector<int> best;
    nn::argmax_rows(q, best);
    int64_t hits = 0;
    for (std::size_t i = 0; i < best.size(); ++i) hits += best[i] == vact[i];
    m.history.steps.push_back(step);
    m.history.train_loss.push_back(loss_count > 0 ? loss_sum / static_cast<double>(loss_count)
                                                  : std::numeric_limits<double>::quiet_NaN());
    m.history.val_loss.push_back(val_loss);
    m.history.val_top1.push_back(static_cast<double>(hits) / static_cast<double>(best.size()));
    loss_sum = 0;
    loss_count = 0;
    if (progress) progress(m.history);
  };

  // Online selection keeps a copy of the best-rated network.
  nn::Network<float> best;
  auto select_now = [&](int64_t step) {
    if (m.history.selection.add(step, selection.score(m.network, m.normalizer), who))
      best = m.network;
  };

  evaluate_now(0);
  for (int64_t step = 1; step <= spec.steps; ++step) {
    draw_without_replacement(idx, bsz, rng);
    for (std::size_t k = 0; k < bsz; ++k) {
      const auto i = static_cast<Eigen::Index>(idx[k]);
      xb.row(static_cast<Eigen::Index>(k)) = x.row(i);
      if (spec.needs_next) xnb.row(static_cast<Eigen::Index>(k)) = xn.row(i);
      ab[k] = train.actions[static_cast<std::size_t>(i)];
      ndb[k] = nd[static_cast<std::size_t>(i)];
    }
    if (spec.needs_starts) {
      draw_without_replacement(idx0, b0, rng);
      for (std::size_t k = 0; k < b0; ++k)
        x0b.row(static_cast<Eigen::Index>(k)) = x0.row(static_cast<Eigen::Index>(idx0[k]));
    }
    m.network.zero_grad();
    const double l =
        loss(m.network, QBatch{xb, ab, xnb, ndb, x0b}, use_target ? &target : nullptr, true);
    require(std::isfinite(l), "{}: the loss diverged at step {} (try a smaller adam.lr)", who,
            step);
    adam.step(m.network.params(), m.network.grads());
    loss_sum += l;
    ++loss_count;
    if (use_target && step % spec.target_update_every == 0) target.params() = m.network.params();
    if (step % spec.eval_every == 0 || step == spec.steps) evaluate_now(step);
    if (selection.every > 0 && (step % selection.every == 0 || step == spec.steps))
      select_now(step);
  }
  m.history.steps_run = spec.steps;
  if (m.history.selected()) m.network = std::move(best);
  return m;
}

}  // namespace batchirl::il
