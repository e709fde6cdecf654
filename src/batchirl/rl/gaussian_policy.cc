#include "batchirl/rl/gaussian_policy.h"

#include <cmath>
#include <limits>

#include "batchirl/core/error.h"

namespace batchirl::rl {

GaussianPolicy::GaussianPolicy(nn::Network<float> network, std::optional<nn::Normalizer> normalizer)
    : network_(std::move(network)), normalizer_(std::move(normalizer)) {
  const nn::Architecture& arch = network_.architecture();
  mean_part_ = arch.part_index("mean");
  require(mean_part_ >= 0 && arch.parts[mean_part_].source.empty() &&
              arch.parts[mean_part_].extra_dim == 0,
          "gaussian policy: the network needs a part 'mean' on the network input");
  obs_dim_ = arch.input_dim;
  act_dim_ = network_.output_dim(mean_part_);
  bool has_log_std = false;
  for (const nn::VectorSpec& v : arch.vectors) {
    if (v.name == "log_std") {
      require(v.size == act_dim_, "gaussian policy: log_std has {} entries, the mean {}", v.size,
              act_dim_);
      has_log_std = true;
    }
  }
  require(has_log_std, "gaussian policy: the network needs a vector 'log_std'");
  if (normalizer_) {
    require(normalizer_->mean.size() == obs_dim_ && normalizer_->std.size() == obs_dim_,
            "gaussian policy: normaliser has {} entries, network input {}",
            normalizer_->mean.size(), obs_dim_);
  }
}

nn::Architecture GaussianPolicy::architecture(int obs_dim, int act_dim, std::vector<int> hidden,
                                              double log_std_init) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  arch.parts.push_back(nn::mlp_part("mean", std::move(hidden), act_dim));
  arch.vectors.push_back(nn::VectorSpec{"log_std", act_dim, log_std_init});
  arch.validate("gaussian policy");
  return arch;
}

ActionSpace GaussianPolicy::action_space() const {
  const float inf = std::numeric_limits<float>::infinity();
  return ActionSpace::box(act_dim_, -inf, inf);
}

void GaussianPolicy::probabilities(const RowMatrixF&, RowMatrixF&) const {
  fail("gaussian policy: Box actions have no probability table (use act or log_prob)");
}

void GaussianPolicy::mean(const RowMatrixF& obs, RowMatrixF& mu) const {
  require(obs.cols() == obs_dim_, "gaussian policy: observations have {} columns, need {}",
          obs.cols(), obs_dim_);
  if (normalizer_) {
    RowMatrixF x = obs;
    normalizer_->apply(x);
    mu = network_.predict(mean_part_, x);
  } else {
    mu = network_.predict(mean_part_, obs);
  }
}

std::vector<double> GaussianPolicy::log_std() const {
  const auto v = network_.vector("log_std");
  return std::vector<double>(v.begin(), v.end());
}

void GaussianPolicy::act(const RowMatrixF& obs, Pcg64* rng, ActionBatch& actions) const {
  actions.kind = ActionKind::kContinuous;
  actions.indices.clear();
  mean(obs, actions.values);
  if (!rng) return;
  const std::vector<double> ls = log_std();
  for (Eigen::Index i = 0; i < actions.values.rows(); ++i) {
    for (int j = 0; j < act_dim_; ++j) {
      actions.values(i, j) =
          static_cast<float>(actions.values(i, j) + std::exp(ls[j]) * rng->normal());
    }
  }
}

void GaussianPolicy::log_prob(const RowMatrixF& obs, const ActionBatch& actions,
                              std::vector<double>& out) const {
  check_actions(actions, action_space(), obs.rows(), "gaussian policy: log_prob");
  RowMatrixF mu;
  mean(obs, mu);
  const std::vector<double> ls = log_std();
  const double half_log_2pi = 0.5 * std::log(2.0 * 3.141592653589793);
  out.assign(static_cast<std::size_t>(obs.rows()), 0.0);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    double lp = 0.0;
    for (int j = 0; j < act_dim_; ++j) {
      const double z = (static_cast<double>(actions.values(i, j)) - mu(i, j)) / std::exp(ls[j]);
      lp += -0.5 * z * z - ls[j] - half_log_2pi;
    }
    out[i] = lp;
  }
}

}  // namespace batchirl::rl
