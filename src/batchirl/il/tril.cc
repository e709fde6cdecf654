#include "batchirl/il/tril.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/core/limits.h"
#include "batchirl/core/progress.h"
#include "batchirl/core/rng.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/data/split.h"
#include "batchirl/data/validation.h"
#include "batchirl/nn/losses.h"
#include "batchirl/rl/action_match.h"

namespace batchirl::il {

namespace {

using nlohmann::json;

constexpr Eigen::Index kEvalChunk = 8192;  // validation rows per forward pass (bounds memory)

void check_dataset(const Dataset& data, bool needs_next) {
  require(data.num_transitions() > 0, "tril: the dataset is empty");
  require(data.action_kind == ActionKind::kDiscrete,
          "tril: action_kind must be discrete, the dataset has continuous actions");
  require(data.num_actions >= 1, "tril: num_actions must be >= 1, got {}", data.num_actions);
  const auto n = data.num_transitions();
  require(data.obs_dim() > 0, "tril: observations have no columns");
  require(data.observations.rows() == n && static_cast<int64_t>(data.actions.size()) == n,
          "tril: {} transitions but observations/actions have {}/{} rows", n,
          data.observations.rows(), data.actions.size());
  batchirl::validate(data, "tril dataset");
  // The transition head's targets; behaviour cloning (lambda = 0) runs on (s, a)-only data.
  if (needs_next) require_next_observations(data, "tril (lambda > 0: the transition head)");
}

RowMatrixF normalised(const nn::Normalizer& norm, const RowMatrixF& obs, int obs_dim,
                      const char* who) {
  require(obs.cols() == obs_dim, "{}: observations have {} columns, the model expects {}", who,
          obs.cols(), obs_dim);
  RowMatrixF x = obs;
  norm.apply(x);
  return x;
}

}  // namespace

void validate(const TrilSettings& s) {
  for (int h : s.hidden)
    require(h > 0 && h <= limits::kMaxLayerWidth,
            "tril settings: hidden widths must be in [1, {}], got {}", limits::kMaxLayerWidth, h);
  require(s.feature_dim <= limits::kMaxLayerWidth,
          "tril settings: feature_dim {} is over the cap of {}", s.feature_dim,
          limits::kMaxLayerWidth);
  require(s.feature_dim > 0, "tril settings: feature_dim must be > 0, got {}", s.feature_dim);
  require(std::isfinite(s.head_gain) && s.head_gain > 0,
          "tril settings: head_gain must be > 0, got {}", s.head_gain);
  require(std::isfinite(s.lambda) && s.lambda >= 0, "tril settings: lambda must be >= 0, got {}",
          s.lambda);
  require(std::isfinite(s.adam.lr) && s.adam.lr > 0, "tril settings: adam.lr must be > 0, got {}",
          s.adam.lr);
  require(std::isfinite(s.adam.eps) && s.adam.eps > 0,
          "tril settings: adam.eps must be > 0, got {}", s.adam.eps);
  require(s.adam.beta1 >= 0 && s.adam.beta1 < 1 && s.adam.beta2 >= 0 && s.adam.beta2 < 1,
          "tril settings: adam.beta1/beta2 must be in [0, 1), got {}/{}", s.adam.beta1,
          s.adam.beta2);
  require(s.batch_size > 0, "tril settings: batch_size must be > 0, got {}", s.batch_size);
  require(s.max_iterations >= 0, "tril settings: max_iterations must be >= 0, got {}",
          s.max_iterations);
  require(s.eval_every > 0, "tril settings: eval_every must be > 0, got {}", s.eval_every);
  require(s.allow_untrained || s.max_iterations > 0,
          "tril settings: allow_untrained = false needs max_iterations > 0 (0 trains nothing)");
  require(std::isfinite(s.min_improvement) && s.min_improvement >= 0,
          "tril settings: min_improvement must be >= 0, got {}", s.min_improvement);
  require(s.patience > 0, "tril settings: patience must be > 0, got {}", s.patience);
  require(std::isfinite(s.stop_below) && s.stop_below >= 0,
          "tril settings: stop_below must be >= 0, got {}", s.stop_below);
  require(s.train_fraction > 0 && s.train_fraction <= 1,
          "tril settings: train_fraction must be in (0, 1], got {}", s.train_fraction);
  require(std::isfinite(s.normalizer_clip) && s.normalizer_clip >= 0,
          "tril settings: normalizer_clip must be >= 0, got {}", s.normalizer_clip);
  require(s.folds >= 2 && s.folds <= 100, "tril settings: folds must be in [2, 100], got {}",
          s.folds);
}

// --- early stopping -----------------------------------------------------------------------------

EarlyStopping::EarlyStopping(double min_improvement, int patience, double stop_below)
    : min_improvement_(min_improvement), stop_below_(stop_below), patience_(patience) {
  require(min_improvement >= 0, "early stopping: min_improvement must be >= 0, got {}",
          min_improvement);
  require(patience > 0, "early stopping: patience must be > 0, got {}", patience);
}

bool EarlyStopping::update(double loss) {
  // NaN compares false everywhere: never best, never an improvement.
  last_was_best_ = loss < best_;
  if (last_was_best_) best_ = loss;
  if (loss < reference_ - min_improvement_) {
    reference_ = loss;
    bad_ = 0;
  } else {
    ++bad_;
  }
  if (stop_below_ > 0 && loss < stop_below_) return true;
  return bad_ >= patience_;
}

// --- architecture and objective -----------------------------------------------------------------

StoppingLoopResult run_stopping_loop(nn::Network<float>& net, const TrilSettings& s,
                                     const std::function<void()>& step,
                                     const std::function<double(int64_t)>& evaluate,
                                     const std::function<void(int64_t, double)>& keep,
                                     const std::function<void(int64_t)>& after_step) {
  EarlyStopping stopping(s.min_improvement, s.patience, s.stop_below);
  nn::Vector<float> kept = net.params();
  auto check = [&](int64_t iteration) {
    const double loss = evaluate(iteration);
    // Without allow_untrained the evaluation at 0 is recorded but is no candidate: neither best
    // nor the reference that patience counts from.
    const bool candidate = iteration > 0 || s.allow_untrained;
    const bool stop = candidate && stopping.update(loss) && s.stopping == TrilStopping::kValidation;
    // kFixed keeps the weights of the last step, so its record is the last evaluation's.
    if ((candidate && stopping.last_was_best()) || s.stopping == TrilStopping::kFixed) {
      kept = net.params();
      keep(iteration, loss);
    }
    return stop;
  };
  bool stop = check(0);
  int64_t it = 0;
  while (!stop && it < s.max_iterations) {
    ++it;
    step();
    if (it % s.eval_every == 0 || it == s.max_iterations) stop = check(it);
    if (after_step) after_step(it);
  }
  net.params() = kept;
  return {it, stop && it < s.max_iterations};
}

nn::Architecture tril_architecture(const TrilSettings& s, int obs_dim, int num_actions) {
  require(obs_dim > 0 && num_actions > 0, "tril: obs_dim and num_actions must be > 0, got {}, {}",
          obs_dim, num_actions);
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  nn::PartSpec trunk{"trunk", "", 0, {}};
  for (int h : s.hidden) trunk.layers.push_back({h, nn::Activation::kTanh, nn::Init::kNormc, 1.0});
  trunk.layers.push_back({s.feature_dim, nn::Activation::kTanh, nn::Init::kNormc, 1.0});
  arch.parts.push_back(trunk);
  arch.parts.push_back(
      nn::mlp_part("action", {}, num_actions, nn::Activation::kTanh, s.head_gain, "trunk"));
  if (s.lambda > 0) {
    arch.parts.push_back(nn::mlp_part("transition", {}, obs_dim, nn::Activation::kTanh, s.head_gain,
                                      "trunk", num_actions));
    arch.vectors.push_back({"log_std", obs_dim, 0.0});
  }
  arch.validate("tril architecture");
  return arch;
}

template <typename T>
typename TrilObjective<T>::Terms TrilObjective<T>::evaluate(nn::Network<T>& net,
                                                            const nn::ConstMatrixRef<T>& x,
                                                            std::span<const int> actions,
                                                            const nn::ConstMatrixRef<T>& next,
                                                            bool grads) {
  const int trunk = net.part("trunk"), act = net.part("action");
  const int trans = lambda_ > 0 ? net.architecture().part_index("transition") : -1;
  Terms t;
  const auto& phi = net.forward(trunk, x);
  t.ce = nn::softmax_cross_entropy<T>(net.forward(act, phi), actions, d_logits_);
  if (trans >= 0) {
    require(next.rows() == x.rows() && next.cols() == net.output_dim(trans),
            "tril: next states are {}x{}, expected {}x{}", next.rows(), next.cols(), x.rows(),
            net.output_dim(trans));
    nn::one_hot<T>(actions, net.output_dim(act), onehot_);
    const auto& mean = net.forward(trans, phi, onehot_);
    if (loss_ == TransitionLoss::kMse) {
      t.transition = nn::mse<T>(mean, next, d_mean_, nn::MseReduction::kMeanAll);
    } else {
      t.transition = nn::gaussian_nll<T>(mean, net.vector("log_std"), next, d_mean_, d_log_std_);
    }
  }
  t.total = t.ce + lambda_ * t.transition;
  if (!grads) return t;
  d_trunk_ = net.backward(act, d_logits_);
  if (trans >= 0) {
    d_mean_ *= static_cast<T>(lambda_);
    d_trunk_ += net.backward(trans, d_mean_).leftCols(net.output_dim(trunk));
    if (loss_ == TransitionLoss::kGaussianNll)
      net.vector_grad("log_std") += static_cast<T>(lambda_) * d_log_std_;
  }
  net.backward(trunk, d_trunk_);
  return t;
}

template class TrilObjective<float>;
template class TrilObjective<double>;

// --- training -----------------------------------------------------------------------------------

TrilModel train_tril(const Dataset& data, const TrilSettings& s) {
  validate(s);
  check_dataset(data, s.lambda > 0);
  if (s.stopping == TrilStopping::kKFold) return train_tril_kfold(data, s);
  return train_tril(split_episodes(data, {s.train_fraction, s.seed}), s);
}

TrilModel train_tril(const Split& split, const TrilSettings& s, const QSelection& selection) {
  validate(s);
  require(selection.every >= 0 && (selection.every == 0 || selection.score),
          "tril: online selection needs every >= 0 and a scorer");
  require(selection.every == 0 || s.stopping == TrilStopping::kFixed,
          "tril: online selection chooses the checkpoint itself, so it needs tril.stopping = "
          "\"fixed\" (got \"{}\")",
          enum_name(s.stopping));
  if (s.stopping == TrilStopping::kKFold) {
    if (split.overlapping) return train_tril_kfold(split.train, s);
    Dataset all = split.train;
    for (int e = 0; e < split.validation.num_episodes(); ++e)
      all.append_episode(split.validation.episode(e));
    return train_tril_kfold(all, s);
  }
  check_dataset(split.train, s.lambda > 0);
  if (s.lambda > 0) require_next_observations(split.validation, "tril (its validation split)");
  const int obs_dim = split.train.obs_dim(), num_actions = split.train.num_actions;
  require(split.validation.num_transitions() > 0 && split.validation.obs_dim() == obs_dim &&
              split.validation.num_actions == num_actions,
          "tril: the validation split is empty or does not match the train split");
  const bool bc = !(s.lambda > 0);
  const char* label = bc ? "bc" : "tril";

  TrilModel model;
  model.settings = s;
  model.obs_dim = obs_dim;
  model.num_actions = num_actions;
  const Normalizer fitted = Normalizer::fit(split.train);
  model.normalizer = nn::make_normalizer(fitted.mean, fitted.std, s.normalizer_clip);
  const auto& norm = model.normalizer;
  TrilHistory& hist = model.history;
  hist.overlapping_split = split.overlapping;
  hist.train_transitions = static_cast<int>(split.train.num_transitions());
  hist.validation_transitions = static_cast<int>(split.validation.num_transitions());

  RowMatrixF x_train = split.train.observations, x_val = split.validation.observations;
  // Behaviour cloning reads no s' (the objective ignores it): N x 0 stand-ins, so (s, a)-only
  // data runs.
  RowMatrixF next_train = bc ? RowMatrixF(x_train.rows(), 0) : split.train.next_observations;
  RowMatrixF next_val = bc ? RowMatrixF(x_val.rows(), 0) : split.validation.next_observations;
  norm.apply(x_train);
  norm.apply(x_val);
  if (!bc) {
    norm.apply(next_train);
    norm.apply(next_val);
  }
  const std::vector<int>& a_train = split.train.actions;
  const std::vector<int>& a_val = split.validation.actions;

  // Independent streams for initialisation and batches (the split uses Pcg64(seed) itself).
  Pcg64 init_rng = seeded_stream(s.seed, 1), batch_rng = seeded_stream(s.seed, 2);
  nn::Network<float>& net = model.network;
  net = nn::Network<float>(tril_architecture(s, obs_dim, num_actions), init_rng);
  nn::Adam<float> adam(s.adam, net.num_params());
  TrilObjective<float> objective(s.lambda, s.transition_loss);
  TrilObjective<float> val_objective(s.lambda, s.transition_loss);

  const int batch = s.batch_size;
  const Eigen::Index n_train = x_train.rows(), n_val = x_val.rows();
  RowMatrixF bx(batch, obs_dim), bnext(batch, bc ? 0 : obs_dim);
  std::vector<int> ba(batch);
  double train_sum = 0.0;
  int64_t train_count = 0;
  Progress progress(label, static_cast<uint64_t>(s.max_iterations), s.quiet);

  // Full validation loss in chunks (weights by rows: every term is a batch mean).
  auto evaluate = [&](int64_t iteration) -> double {
    double total = 0, ce = 0, tr = 0;
    for (Eigen::Index begin = 0; begin < n_val; begin += kEvalChunk) {
      const Eigen::Index rows = std::min(kEvalChunk, n_val - begin);
      const auto t = val_objective.evaluate(
          net, x_val.middleRows(begin, rows),
          std::span<const int>(a_val.data() + begin, static_cast<std::size_t>(rows)),
          next_val.middleRows(begin, rows), false);
      const double w = static_cast<double>(rows) / static_cast<double>(n_val);
      total += w * t.total;
      ce += w * t.ce;
      tr += w * t.transition;
    }
    const TrilPolicy policy(net, norm, label);
    const double accuracy = top1_accuracy(policy, split.validation);
    hist.iterations.push_back(iteration);
    hist.train_loss.push_back(train_count > 0 ? train_sum / static_cast<double>(train_count)
                                              : std::numeric_limits<double>::quiet_NaN());
    hist.val_loss.push_back(total);
    hist.val_ce.push_back(ce);
    hist.val_transition.push_back(tr);
    hist.val_accuracy.push_back(accuracy);
    train_sum = 0;
    train_count = 0;
    progress.update(static_cast<uint64_t>(iteration),
                    fmt::format("val loss {:.4f} acc {:.3f}", total, accuracy));
    return total;
  };
  auto step = [&] {
    for (int b = 0; b < batch; ++b) {
      const auto i = static_cast<Eigen::Index>(batch_rng.below(static_cast<uint64_t>(n_train)));
      bx.row(b) = x_train.row(i);
      bnext.row(b) = next_train.row(i);
      ba[b] = a_train[i];
    }
    net.zero_grad();
    train_sum += objective.evaluate(net, bx, ba, bnext, true).total;
    ++train_count;
    adam.step(net.params(), net.grads());
  };
  auto keep = [&](int64_t iteration, double loss) {
    hist.best_iteration = iteration;
    hist.best_val_loss = loss;
  };
  // Online selection keeps a copy of the best-rated weights.
  nn::Vector<float> selected;
  auto select = [&](int64_t iteration) {
    if (iteration % selection.every != 0 && iteration != s.max_iterations) return;
    if (hist.selection.add(iteration, selection.score(net, norm), label)) selected = net.params();
  };
  const StoppingLoopResult loop =
      run_stopping_loop(net, s, step, evaluate, keep,
                        selection.every > 0 ? std::function<void(int64_t)>(select) : nullptr);
  hist.iterations_run = loop.iterations_run;
  hist.stopped_early = loop.stopped_early;
  if (hist.selected()) {
    net.params() = selected;
    hist.best_iteration = hist.selection.selected_step;
    // Its validation loss where it was evaluated there (selection.every a multiple of eval_every).
    hist.best_val_loss = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t i = 0; i < hist.iterations.size(); ++i)
      if (hist.iterations[i] == hist.selection.selected_step) hist.best_val_loss = hist.val_loss[i];
  }
  progress.finish(
      fmt::format("best val loss {:.4f} at iteration {}", hist.best_val_loss, hist.best_iteration));
  return model;
}

namespace {

// Rows [b, e) of a one-episode dataset as an episode of its own: a block that stops before the
// episode's end is truncated (its s' is recorded; learners bootstrap there).
Episode block_of(const Dataset& d, const std::vector<int64_t>& t, int64_t b, int64_t e) {
  Episode ep;
  ep.observations = d.observations.middleRows(b, e - b);
  if (d.has_next_observations()) {
    ep.next_observations = d.next_observations.middleRows(b, e - b);
  } else {
    ep.next_observations.resize(0, d.obs_dim());
  }
  ep.actions.assign(d.actions.begin() + b, d.actions.begin() + e);
  ep.rewards.assign(d.rewards.begin() + b, d.rewards.begin() + e);
  ep.time_steps.assign(t.begin() + b, t.begin() + e);
  const bool last = e == d.num_transitions();
  ep.terminated = last && d.terminated[e - 1];
  ep.truncated = !last || d.truncated[e - 1];
  return ep;
}

// The (train, validation) pairs of train_tril_kfold (see tril.h).
std::vector<Split> kfold_splits(const Dataset& data, int folds, uint64_t seed, std::string& unit) {
  std::vector<Split> out;
  const int num_episodes = data.num_episodes();
  if (num_episodes >= 2) {
    unit = "episodes";
    const int k = std::min(folds, num_episodes);
    std::vector<int> ids(static_cast<std::size_t>(num_episodes));
    std::iota(ids.begin(), ids.end(), 0);
    Pcg64 rng = seeded_stream(seed, 3);  // 1, 2: initialisation and batches
    rng.shuffle(ids.begin(), ids.end());
    for (int j = 0; j < k; ++j) {
      Split s;
      for (std::size_t i = 0; i < ids.size(); ++i)
        (static_cast<int>(i % static_cast<std::size_t>(k)) == j ? s.validation_episodes
                                                                : s.train_episodes)
            .push_back(ids[i]);
      std::sort(s.train_episodes.begin(), s.train_episodes.end());
      std::sort(s.validation_episodes.begin(), s.validation_episodes.end());
      s.train = data.subset(s.train_episodes);
      s.validation = data.subset(s.validation_episodes);
      s.test = data.empty_like();
      out.push_back(std::move(s));
    }
    return out;
  }
  unit = "blocks";
  const int64_t n = data.num_transitions();
  require(n >= 2, "tril: stopping = \"kfold\" needs at least 2 transitions, got {}", n);
  const int k = static_cast<int>(std::min<int64_t>(folds, n));
  const std::vector<int64_t> t = data.time_steps();
  std::vector<int64_t> edge(static_cast<std::size_t>(k) + 1);
  for (int j = 0; j <= k; ++j) edge[j] = n * j / k;
  for (int j = 0; j < k; ++j) {
    Split s;
    s.train = data.empty_like();
    s.validation = data.empty_like();
    s.test = data.empty_like();
    for (int i = 0; i < k; ++i)
      (i == j ? s.validation : s.train).append_episode(block_of(data, t, edge[i], edge[i + 1]));
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

TrilModel train_tril_kfold(const Dataset& data, const TrilSettings& s) {
  validate(s);
  check_dataset(data, s.lambda > 0);
  require(data.action_kind == ActionKind::kDiscrete,
          "tril: stopping = \"kfold\" is for discrete actions");
  TrilSettings fold = s;
  fold.stopping = TrilStopping::kFixed;  // every fold runs max_iterations, validated throughout
  std::string unit;
  const std::vector<Split> splits = kfold_splits(data, s.folds, s.seed, unit);
  std::vector<int64_t> iterations;
  std::vector<double> sum, top1;
  for (std::size_t j = 0; j < splits.size(); ++j) {
    const TrilHistory h = train_tril(splits[j], fold).history;
    if (j == 0) {
      iterations = h.iterations;
      sum.assign(h.val_loss.size(), 0.0);
      top1.assign(h.val_accuracy.size(), 0.0);
    }
    require(h.iterations == iterations, "tril: kfold: fold {} evaluated at other iterations", j);
    for (std::size_t i = 0; i < sum.size(); ++i) {
      sum[i] += h.val_loss[i];
      top1[i] += h.val_accuracy[i];
    }
  }
  for (double& v : sum) v /= static_cast<double>(splits.size());
  for (double& v : top1) v /= static_cast<double>(splits.size());
  // What is minimised: the loss, or the top-1 error 1 − match.
  auto score = [&](std::size_t i) {
    return s.kfold_select == KFoldSelect::kLoss ? sum[i] : 1.0 - top1[i];
  };
  // iterations[0] is 0, the untrained network; validate() guarantees a later evaluation.
  const std::size_t first = s.allow_untrained ? 0 : 1;
  std::size_t best = first;
  for (std::size_t i = first + 1; i < sum.size(); ++i)
    if (score(i) < score(best)) best = i;  // strict: the earliest on ties
  // Every episode, the chosen count of steps (the same streams as every fold's: seed).
  TrilSettings final_settings = fold;
  final_settings.max_iterations = iterations[best];
  Split all;
  all.train = data;
  all.validation = data;
  all.test = data.empty_like();
  all.overlapping = true;
  TrilModel model = train_tril(all, final_settings);
  model.settings = s;
  TrilHistory& h = model.history;
  h.kfold_unit = unit;
  h.kfold_folds = static_cast<int>(splits.size());
  h.kfold_iterations = std::move(iterations);
  h.kfold_mean_val_loss = std::move(sum);
  h.kfold_mean_val_top1 = std::move(top1);
  h.best_val_loss = h.kfold_mean_val_loss[best];
  return model;
}

TrilModel train_bc(const Split& split, TrilSettings settings, const QSelection& selection) {
  settings.lambda = 0.0;
  return train_tril(split, settings, selection);
}

TrilModel train_bc(const Dataset& data, TrilSettings settings) {
  settings.lambda = 0.0;
  return train_tril(data, settings);
}

// --- model queries ------------------------------------------------------------------------------

RowMatrixF TrilModel::normalise(const RowMatrixF& obs) const {
  return normalised(normalizer, obs, obs_dim, "tril model");
}

RowMatrixF TrilModel::trunk_features(const RowMatrixF& obs) const {
  return network.predict(network.part("trunk"), normalise(obs));
}

RowMatrixF TrilModel::action_logits(const RowMatrixF& obs) const {
  return network.predict(network.part("action"), normalise(obs));
}

RowMatrixF TrilModel::predict_next_state(const RowMatrixF& obs,
                                         std::span<const int32_t> actions) const {
  require(has_transition_head(), "tril model: no transition head (trained with lambda = 0)");
  require(static_cast<Eigen::Index>(actions.size()) == obs.rows(),
          "tril model: {} observations but {} actions", obs.rows(), actions.size());
  RowMatrixF onehot;
  nn::one_hot<float>(actions, num_actions, onehot);
  RowMatrixF next = network.predict(network.part("transition"), normalise(obs), onehot);
  for (Eigen::Index d = 0; d < next.cols(); ++d) {
    const auto m = static_cast<float>(normalizer.mean[d]),
               sd = static_cast<float>(normalizer.std[d]);
    next.col(d) = (next.col(d).array() * sd + m).matrix();
  }
  return next;
}

// --- policy -------------------------------------------------------------------------------------

TrilPolicy::TrilPolicy(const TrilModel& model)
    : TrilPolicy(model.network, model.normalizer, model.has_transition_head() ? "tril" : "bc") {}

TrilPolicy::TrilPolicy(nn::Network<float> network, nn::Normalizer normalizer, std::string name)
    : network_(std::move(network)), normalizer_(std::move(normalizer)), name_(std::move(name)) {
  action_part_ = network_.part("action");
  obs_dim_ = network_.architecture().input_dim;
  num_actions_ = network_.output_dim(action_part_);
  require(normalizer_.mean.size() == obs_dim_ && normalizer_.std.size() == obs_dim_,
          "tril policy: normaliser has {} entries, the network input {}", normalizer_.mean.size(),
          obs_dim_);
}

void TrilPolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  const RowMatrixF logits =
      network_.predict(action_part_, normalised(normalizer_, obs, obs_dim_, "tril policy"));
  nn::softmax<float>(logits, probs);
}

// --- features -----------------------------------------------------------------------------------

TrilFeatures::TrilFeatures(const TrilModel& model, TrilFeatureMode mode)
    : network_(model.network),
      normalizer_(model.normalizer),
      mode_(mode),
      trunk_part_(model.network.part("trunk")),
      obs_dim_(model.obs_dim),
      num_actions_(model.num_actions),
      feature_dim_(model.feature_dim()) {}

int TrilFeatures::dim() const {
  return mode_ == TrilFeatureMode::kTrunkByAction ? feature_dim_ * num_actions_
                                                  : feature_dim_ + num_actions_;
}

std::string TrilFeatures::name() const { return "tril:" + enum_name(mode_); }

void TrilFeatures::features(const RowMatrixF& obs, std::span<const int32_t> actions,
                            RowMatrixD& out) const {
  require(static_cast<Eigen::Index>(actions.size()) == obs.rows(),
          "tril features: {} observations but {} actions", obs.rows(), actions.size());
  const RowMatrixF h =
      network_.predict(trunk_part_, normalised(normalizer_, obs, obs_dim_, "tril features"));
  const int f = feature_dim_;
  out.setZero(obs.rows(), dim());
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    const int a = actions[i];
    require(a >= 0 && a < num_actions_, "tril features: action row {}: {} is outside [0, {})", i, a,
            num_actions_);
    const auto hi = h.row(i).cast<double>();
    switch (mode_) {
      case TrilFeatureMode::kTrunkOnehot:
        out.row(i).head(f) = (hi.array() + 1.0) * 0.5;
        out(i, f + a) = 1.0;
        break;
      case TrilFeatureMode::kTrunkByAction:
        out.row(i).segment(static_cast<Eigen::Index>(a) * f, f) = (hi.array() + 1.0) * 0.5;
        break;
      case TrilFeatureMode::kAuthors:
        out.row(i).head(f) = hi;
        out(i, f + a) = 1.0;
        break;
    }
  }
}

// --- settings JSON and model files --------------------------------------------------------------

namespace {

json history_to_json(const TrilHistory& h) {
  auto numbers = [](const std::vector<double>& v) {
    json a = json::array();
    for (double x : v) a.push_back(finite_or_null(x));
    return a;
  };
  json out{{"iterations", h.iterations},
           {"train_loss", numbers(h.train_loss)},
           {"val_loss", numbers(h.val_loss)},
           {"val_ce", numbers(h.val_ce)},
           {"val_transition", numbers(h.val_transition)},
           {"val_accuracy", numbers(h.val_accuracy)},
           {"iterations_run", h.iterations_run},
           {"best_iteration", h.best_iteration},
           {"best_val_loss", finite_or_null(h.best_val_loss)},
           {"stopped_early", h.stopped_early},
           {"overlapping_split", h.overlapping_split},
           {"train_transitions", h.train_transitions},
           {"validation_transitions", h.validation_transitions}};
  if (h.selected())  // written only when used, so batch runs' files are as they were
    out["online_selection"] = selection_to_json(h.selection);
  if (!h.kfold_unit.empty()) {
    out["kfold"] = {{"unit", h.kfold_unit},
                    {"folds", h.kfold_folds},
                    {"iterations", h.kfold_iterations},
                    {"mean_val_loss", numbers(h.kfold_mean_val_loss)},
                    {"mean_val_top1", numbers(h.kfold_mean_val_top1)}};
  }
  return out;
}

TrilHistory history_from_json(const json& j) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto numbers = [&](const char* key) {
    std::vector<double> v;
    for (const auto& x : j.at(key)) v.push_back(number_or(x, nan));
    return v;
  };
  TrilHistory h;
  h.iterations = j.at("iterations").get<std::vector<int64_t>>();
  h.train_loss = numbers("train_loss");
  h.val_loss = numbers("val_loss");
  h.val_ce = numbers("val_ce");
  h.val_transition = numbers("val_transition");
  h.val_accuracy = numbers("val_accuracy");
  h.iterations_run = j.at("iterations_run").get<int64_t>();
  h.best_iteration = j.at("best_iteration").get<int64_t>();
  h.best_val_loss = number_or(j.at("best_val_loss"), std::numeric_limits<double>::infinity());
  h.stopped_early = j.at("stopped_early").get<bool>();
  h.overlapping_split = j.at("overlapping_split").get<bool>();
  h.train_transitions = j.at("train_transitions").get<int>();
  h.validation_transitions = j.at("validation_transitions").get<int>();
  if (j.contains("online_selection"))
    h.selection = selection_from_json(j.at("online_selection"), "history");
  if (j.contains("kfold")) {  // files from before kfold have none
    const json& k = j.at("kfold");
    h.kfold_unit = k.at("unit").get<std::string>();
    h.kfold_folds = k.at("folds").get<int>();
    h.kfold_iterations = k.at("iterations").get<std::vector<int64_t>>();
    for (const auto& x : k.at("mean_val_loss")) h.kfold_mean_val_loss.push_back(number_or(x, nan));
    for (const auto& x : k.value("mean_val_top1", json::array()))
      h.kfold_mean_val_top1.push_back(number_or(x, nan));
  }
  return h;
}

}  // namespace

void save_tril(const std::filesystem::path& path, const TrilModel& model) {
  nn::ModelExtras extras;
  extras.normalizer = model.normalizer;
  extras.metadata = json{{"kind", "tril"},
                         {"obs_dim", model.obs_dim},
                         {"num_actions", model.num_actions},
                         {"settings", settings_to_json(model.settings)},
                         {"history", history_to_json(model.history)}}
                        .dump();
  nn::save_model<float>(path, model.network, extras);
}

TrilModel load_tril(const std::filesystem::path& path) {
  const std::string where = path.string();
  nn::LoadedModel<float> loaded = nn::load_model<float>(path);
  json meta;
  try {
    meta = json::parse(loaded.extras.metadata);
  } catch (const json::exception&) {
    fail("{}: metadata: not JSON, so not a TRIL model", where);
  }
  require(meta.is_object() && meta.value("kind", "") == "tril",
          "{}: metadata.kind: not a TRIL model", where);
  TrilModel model;
  try {
    model.obs_dim = meta.at("obs_dim").get<int>();
    model.num_actions = meta.at("num_actions").get<int>();
    model.history = history_from_json(meta.at("history"));
  } catch (const json::exception& e) {
    fail("{}: metadata: {}", where, e.what());
  } catch (const Error& e) {
    fail("{}: metadata: {}", where, e.what());
  }
  require(meta.contains("settings"), "{}: metadata.settings: missing", where);
  model.settings =
      settings_from_json<TrilSettings>(meta.at("settings"), where + ": metadata.settings");
  nn::Architecture expected;
  try {
    expected = tril_architecture(model.settings, model.obs_dim, model.num_actions);
  } catch (const Error& e) {
    fail("{}: metadata: {}", where, e.what());
  }
  require(loaded.network.architecture() == expected,
          "{}: architecture: does not match the TRIL settings stored with it", where);
  require(loaded.extras.normalizer.has_value(), "{}: normalizer: missing", where);
  model.normalizer = *loaded.extras.normalizer;
  require(model.normalizer.mean.size() == model.obs_dim, "{}: normalizer: {} entries, expected {}",
          where, model.normalizer.mean.size(), model.obs_dim);
  model.network = std::move(loaded.network);
  return model;
}

}  // namespace batchirl::il
