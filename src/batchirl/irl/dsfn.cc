#include "batchirl/irl/dsfn.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "batchirl/core/error.h"
#include "batchirl/core/limits.h"
#include "batchirl/core/progress.h"
#include "batchirl/core/rng.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/nn/losses.h"

namespace batchirl::irl {
namespace {

// Rows evaluated per forward when a whole split is scored (bounds the activations' memory).
constexpr Eigen::Index kChunk = 4096;

void check_data(const Dataset& data, const char* which, const FeatureMap& phi, const Policy& pi) {
  require(data.num_transitions() > 0, "dsfn: {} data is empty", which);
  require(data.action_kind == ActionKind::kDiscrete,
          "dsfn: {} data has continuous actions; DSFN needs discrete actions", which);
  require_next_observations(data, fmt::format("dsfn ({} data)", which));
  require(data.observations.rows() == data.num_transitions() &&
              data.next_observations.rows() == data.num_transitions() &&
              static_cast<int64_t>(data.actions.size()) == data.num_transitions() &&
              static_cast<int64_t>(data.terminated.size()) == data.num_transitions(),
          "dsfn: {} data: observations/next_observations/actions/terminated lengths disagree",
          which);
  require(data.obs_dim() == phi.obs_dim(),
          "dsfn: {} data obs_dim {} differs from feature map \"{}\" obs_dim {}", which,
          data.obs_dim(), phi.name(), phi.obs_dim());
  require(data.obs_dim() == pi.obs_dim(), "dsfn: {} data obs_dim {} differs from policy obs_dim {}",
          which, data.obs_dim(), pi.obs_dim());
  require(data.num_actions == phi.num_actions(),
          "dsfn: {} data num_actions {} differs from feature map \"{}\" num_actions {}", which,
          data.num_actions, phi.name(), phi.num_actions());
  require(data.num_actions == pi.num_actions(),
          "dsfn: {} data num_actions {} differs from policy \"{}\" num_actions {}", which,
          data.num_actions, pi.name(), pi.num_actions());
  for (int64_t i = 0; i < data.num_transitions(); ++i)
    require(data.actions[i] >= 0 && data.actions[i] < data.num_actions,
            "dsfn: {} data: actions[{}] = {} outside [0, {})", which, i, data.actions[i],
            data.num_actions);
}

// Everything an iteration reads, computed once per fit: normalised s and s′, φ(s,a) (float, the
// network's precision), π(·|s′), the action and the termination flag of every transition.
struct Prepared {
  RowMatrixF x, x_next, phi, next_probs;
  std::vector<int32_t> actions;
  std::vector<uint8_t> terminated;
  Eigen::Index size() const { return x.rows(); }
};

Prepared prepare(const Dataset& data, const char* which, const FeatureMap& phi, const Policy& pi,
                 const nn::Normalizer& normalizer) {
  Prepared p;
  p.x = data.observations;
  p.x_next = data.next_observations;
  normalizer.apply(p.x);
  normalizer.apply(p.x_next);
  RowMatrixD features;
  phi.features(data.observations, data.actions, features);
  require(features.rows() == data.num_transitions() && features.cols() == phi.dim(),
          "dsfn: feature map \"{}\" returned {}x{} features for {} transitions (dim {})",
          phi.name(), features.rows(), features.cols(), data.num_transitions(), phi.dim());
  require(features.allFinite(), "dsfn: feature map \"{}\" gave non-finite φ on {} data", phi.name(),
          which);
  p.phi = features.cast<float>();
  pi.probabilities(data.next_observations, p.next_probs);
  require(p.next_probs.rows() == data.num_transitions() &&
              p.next_probs.cols() == data.num_actions && p.next_probs.allFinite(),
          "dsfn: policy \"{}\" gave malformed or non-finite π(·|s′) on {} data", pi.name(), which);
  p.actions = data.actions;
  p.terminated = data.terminated;
  // Gymnasium may set both flags on one step; terminated wins (dataset.h), so only it is read.
  return p;
}

// Squared-norm TD error of rows [begin, end) given the heads at s and s′ (head units).
double td_sum(const RowMatrixF& head, const RowMatrixF& next_head, const Prepared& p,
              Eigen::Index begin, double gamma, double phi_scale, double k, int d) {
  const Eigen::Index n = head.rows();
  RowMatrixF phi = p.phi.middleRows(begin, n), probs = p.next_probs.middleRows(begin, n), y;
  std::span<const uint8_t> term(p.terminated.data() + begin, static_cast<std::size_t>(n));
  dsfn_td_targets(phi, probs, next_head, term, gamma, phi_scale, y);
  double sum = 0.0;
  for (Eigen::Index b = 0; b < n; ++b) {
    const int a = p.actions[begin + b];
    for (int j = 0; j < d; ++j) {
      const double e = k * (static_cast<double>(head(b, a * d + j)) - y(b, j));
      sum += e * e;
    }
  }
  return sum;
}

// Validation TD loss of the online network (its own bootstrap), in units of μ.
double split_loss(nn::Network<float>& net, const Prepared& p, double gamma, double phi_scale,
                  double k, int d) {
  double sum = 0.0;
  RowMatrixF head;
  for (Eigen::Index begin = 0; begin < p.size(); begin += kChunk) {
    const Eigen::Index n = std::min(kChunk, p.size() - begin);
    head = net.forward(0, p.x.middleRows(begin, n));
    const RowMatrixF& next_head = net.forward(0, p.x_next.middleRows(begin, n));
    sum += td_sum(head, next_head, p, begin, gamma, phi_scale, k, d);
  }
  return sum / static_cast<double>(p.size());
}

}  // namespace

void validate(const DsfnSettings& s) {
  require(std::isfinite(s.gamma) && s.gamma >= 0.0 && s.gamma < 1.0,
          "gamma: must be in [0, 1), got {}", s.gamma);
  require(s.batch_size > 0, "batch_size: must be positive, got {}", s.batch_size);
  require(s.tau > 0.0 && s.tau <= 1.0, "tau: must be in (0, 1], got {}", s.tau);
  require(s.max_iterations >= 0, "max_iterations: must be >= 0, got {}", s.max_iterations);
  require(s.eval_every > 0, "eval_every: must be positive, got {}", s.eval_every);
  require(std::isfinite(s.delta) && s.delta >= 0.0, "delta: must be >= 0, got {}", s.delta);
  require(s.grad_clip >= 0.0, "grad_clip: must be >= 0, got {}", s.grad_clip);
  require(std::isfinite(s.head_gain) && s.head_gain > 0, "head_gain: must be > 0, got {}",
          s.head_gain);
  require(s.adam.lr > 0.0, "adam.lr: must be positive, got {}", s.adam.lr);
  for (int w : s.hidden)
    require(w > 0 && w <= limits::kMaxLayerWidth, "hidden: width {} is not in [1, {}]", w,
            limits::kMaxLayerWidth);
}

void dsfn_td_targets(const RowMatrixF& phi, const RowMatrixF& next_probs,
                     const RowMatrixF& next_head, std::span<const uint8_t> terminated, double gamma,
                     double phi_scale, RowMatrixF& targets) {
  const Eigen::Index n = phi.rows(), d = phi.cols(), na = next_probs.cols();
  require(next_probs.rows() == n && next_head.rows() == n &&
              static_cast<Eigen::Index>(terminated.size()) == n && next_head.cols() == na * d,
          "dsfn: td targets: phi {}x{}, next_probs {}x{}, next_head {}x{}, terminated {} disagree",
          n, d, next_probs.rows(), na, next_head.rows(), next_head.cols(), terminated.size());
  targets.resize(n, d);
  const float g = static_cast<float>(gamma), c = static_cast<float>(phi_scale);
  for (Eigen::Index b = 0; b < n; ++b) {
    auto y = targets.row(b);
    y = c * phi.row(b);
    if (terminated[b]) continue;  // true termination only: truncation bootstraps
    for (Eigen::Index a = 0; a < na; ++a) {
      const float w = g * next_probs(b, a);
      if (w != 0.0f) y += w * next_head.row(b).segment(a * d, d);
    }
  }
}

// --- DsfnModel ------------------------------------------------------------------------------

DsfnModel::DsfnModel(nn::Network<float> network, nn::Normalizer normalizer, int num_actions,
                     int dim, double gamma, double output_scale)
    : network_(std::move(network)),
      normalizer_(std::move(normalizer)),
      num_actions_(num_actions),
      dim_(dim),
      gamma_(gamma),
      output_scale_(output_scale) {
  require(network_.num_parts() == 1 && network_.output_dim(0) == num_actions * dim,
          "dsfn model: network output {} is not num_actions {} x dim {}",
          network_.num_parts() ? network_.output_dim(0) : 0, num_actions, dim);
  require(normalizer_.mean.size() == obs_dim() && normalizer_.std.size() == obs_dim(),
          "dsfn model: normalizer has {} entries for obs_dim {}", normalizer_.mean.size(),
          obs_dim());
}

RowMatrixD DsfnModel::mu_all(const RowMatrixF& obs) const {
  require(obs.cols() == obs_dim(), "dsfn model: observations have {} columns, expected {}",
          obs.cols(), obs_dim());
  RowMatrixF x = obs;
  normalizer_.apply(x);
  RowMatrixD out = network_.predict(0, x).cast<double>();
  out *= output_scale_;
  return out;
}

double DsfnModel::td_loss(const Dataset& data, const FeatureMap& phi, const Policy& pi) const {
  check_data(data, "evaluation", phi, pi);
  require(phi.dim() == dim_, "dsfn model: feature map \"{}\" dim {} differs from the model's {}",
          phi.name(), phi.dim(), dim_);
  Prepared p = prepare(data, "evaluation", phi, pi, normalizer_);
  const double phi_scale = 1.0 / output_scale_;
  double sum = 0.0;
  for (Eigen::Index begin = 0; begin < p.size(); begin += kChunk) {
    const Eigen::Index n = std::min(kChunk, p.size() - begin);
    RowMatrixF head = network_.predict(0, p.x.middleRows(begin, n));
    RowMatrixF next_head = network_.predict(0, p.x_next.middleRows(begin, n));
    sum += td_sum(head, next_head, p, begin, gamma_, phi_scale, output_scale_, dim_);
  }
  return sum / static_cast<double>(p.size());
}

// --- fitting --------------------------------------------------------------------------------

DsfnModel Dsfn::fit(const Dataset& train, const Dataset& val, const FeatureMap& phi,
                    const Policy& pi, const DsfnSettings& s) {
  const auto start = std::chrono::steady_clock::now();
  try {
    validate(s);
  } catch (const Error& e) {
    fail("dsfn: settings.{}", e.what());
  }
  check_data(train, "train", phi, pi);
  check_data(val, "validation", phi, pi);
  require(phi.dim() > 0, "dsfn: feature map \"{}\" has dim {}", phi.name(), phi.dim());
  const int na = train.num_actions, d = phi.dim(), obs_dim = train.obs_dim();

  // Standardise on the train split's states (thesis: "state normalizer Y").
  const Normalizer fitted = Normalizer::fit(train);
  const nn::Normalizer normalizer = nn::make_normalizer(fitted.mean, fitted.std);
  const Prepared tr = prepare(train, "train", phi, pi, normalizer);
  const Prepared va = prepare(val, "validation", phi, pi, normalizer);

  // k: μ = k·head. phi_scale = 1/k puts the targets in head units. The loss in μ units is
  // k²·Σ(head − y_head)², so its gradient w.r.t. the head carries k² too.
  const double k = s.scale_by_one_minus_gamma ? 1.0 / (1.0 - s.gamma) : 1.0;
  const double phi_scale = 1.0 / k;

  nn::Architecture arch;
  arch.input_dim = obs_dim;
  arch.parts.push_back(nn::mlp_part("mu", s.hidden, na * d, nn::Activation::kTanh, s.head_gain));
  Pcg64 rng(s.seed);
  nn::Network<float> online(arch, rng);
  nn::Network<float> target = online;
  nn::Adam<float> adam(s.adam, online.num_params());

  const int bsz = s.batch_size;
  RowMatrixF xb(bsz, obs_dim), xnb(bsz, obs_dim), phib(bsz, d), probsb(bsz, na), next_head, y;
  RowMatrixF d_head = RowMatrixF::Zero(bsz, na * d);
  std::vector<uint8_t> termb(bsz);
  std::vector<int> ab(bsz), idx(bsz);
  const float grad_factor = static_cast<float>(2.0 * k * k / bsz);

  DsfnFitInfo info;
  Progress progress("dsfn", static_cast<uint64_t>(s.max_iterations), s.quiet);
  double train_sum = 0.0;
  int64_t train_count = 0;
  auto check = [&](int64_t it) {
    DsfnCheck c;
    c.iteration = it;
    c.train_loss = train_count ? train_sum / static_cast<double>(train_count) : 0.0;
    c.val_loss = split_loss(online, va, s.gamma, phi_scale, k, d);
    train_sum = 0.0;
    train_count = 0;
    info.checks.push_back(c);
    info.val_loss = c.val_loss;
    info.converged = c.val_loss < s.delta;
    progress.update(static_cast<uint64_t>(it), fmt::format("val td {:.4g}", c.val_loss));
    return info.converged;
  };

  int64_t it = 0;
  while (it < s.max_iterations) {
    for (int b = 0; b < bsz; ++b) {
      const auto i = static_cast<Eigen::Index>(rng.below(static_cast<uint64_t>(tr.size())));
      idx[b] = static_cast<int>(i);
      xb.row(b) = tr.x.row(i);
      xnb.row(b) = tr.x_next.row(i);
      phib.row(b) = tr.phi.row(i);
      probsb.row(b) = tr.next_probs.row(i);
      termb[b] = tr.terminated[i];
      ab[b] = tr.actions[i];
    }
    next_head = target.forward(0, xnb);
    dsfn_td_targets(phib, probsb, next_head, termb, s.gamma, phi_scale, y);
    const RowMatrixF& head = online.forward(0, xb);
    double loss = 0.0;
    for (int b = 0; b < bsz; ++b) {
      auto block = d_head.row(b).segment(ab[b] * d, d);
      block = head.row(b).segment(ab[b] * d, d) - y.row(b);
      loss += static_cast<double>(block.squaredNorm());
      block *= grad_factor;
    }
    train_sum += loss * k * k / bsz;
    ++train_count;
    online.zero_grad();
    online.backward(0, d_head);
    for (int b = 0; b < bsz; ++b) d_head.row(b).segment(ab[b] * d, d).setZero();
    if (s.grad_clip > 0.0) nn::clip_grad_norm(online.grads(), s.grad_clip);
    adam.step(online.params(), online.grads());
    nn::polyak_update(target.params(), online.params(), s.tau);
    ++it;
    if (it % s.eval_every == 0 && check(it)) break;
  }
  // The last check must describe the weights kept.
  if (info.checks.empty() || info.checks.back().iteration != it) check(it);
  info.iterations = it;
  info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.finish(fmt::format("{} iterations, val td {:.4g}{}", it, info.val_loss,
                              info.converged ? " < delta" : ""));

  DsfnModel model(std::move(online), std::move(normalizer), na, d, s.gamma, k);
  model.set_info(std::move(info));
  return model;
}

// --- estimator ------------------------------------------------------------------------------

DsfnEstimator::DsfnEstimator(const Dataset& train, const Dataset& val, const FeatureMap& phi,
                             DsfnSettings settings)
    : MuEstimator(train, val), phi_(phi), settings_(std::move(settings)) {
  require(train.num_episodes() > 0 && val.num_episodes() > 0,
          "dsfn estimator: train ({} episodes) and validation ({} episodes) must be non-empty",
          train.num_episodes(), val.num_episodes());
}

std::shared_ptr<const MuModel> DsfnEstimator::fit(const Policy& pi) {
  return std::make_shared<DsfnModel>(Dsfn::fit(train_, validation_, phi_, pi, settings_));
}

}  // namespace batchirl::irl
