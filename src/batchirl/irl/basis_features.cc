#include "batchirl/irl/basis_features.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "batchirl/core/error.h"

namespace batchirl::irl {
namespace {

constexpr double kUnbounded = 1e30;

void check_states(const Eigen::MatrixXd& states, int num_actions) {
  require(states.rows() >= 2 && states.cols() >= 1,
          "basis features: need at least 2 fit states of dimension >= 1 (got {} x {})",
          states.rows(), states.cols());
  require(states.allFinite(), "basis features: fit states contain a non-finite value");
  require(num_actions >= 1, "basis features: num_actions must be >= 1 (got {})", num_actions);
}

}  // namespace

Eigen::MatrixXd sample_box(std::span<const float> low, std::span<const float> high, std::size_t n,
                           Pcg64& rng) {
  require(low.size() == high.size() && !low.empty(),
          "sample_box: low and high must be non-empty and of equal size (got {} and {})",
          low.size(), high.size());
  require(n >= 1, "sample_box: n must be >= 1");
  for (std::size_t i = 0; i < low.size(); ++i) {
    require(!std::isnan(low[i]) && !std::isnan(high[i]) && low[i] <= high[i],
            "sample_box: bounds of coordinate {} are invalid ({}, {})", i, low[i], high[i]);
  }
  const auto d = static_cast<Eigen::Index>(low.size());
  Eigen::MatrixXd out(static_cast<Eigen::Index>(n), d);
  for (Eigen::Index r = 0; r < out.rows(); ++r) {
    for (Eigen::Index i = 0; i < d; ++i) {
      double lo = low[static_cast<std::size_t>(i)], hi = high[static_cast<std::size_t>(i)];
      bool unbounded = std::abs(lo) >= kUnbounded || std::abs(hi) >= kUnbounded;
      out(r, i) = unbounded ? rng.normal() : rng.uniform(lo, hi);
    }
  }
  return out;
}

void BasisFeatures::fit_standardiser(const Eigen::MatrixXd& states, int num_actions) {
  check_states(states, num_actions);
  num_actions_ = num_actions;
  mean_ = states.colwise().mean().transpose();
  // Population standard deviation, as sklearn's StandardScaler; a constant column keeps scale 1.
  scale_ =
      ((states.rowwise() - mean_.transpose()).array().square().colwise().mean().sqrt()).transpose();
  for (Eigen::Index i = 0; i < scale_.size(); ++i)
    if (!(scale_[i] > 0.0)) scale_[i] = 1.0;
}

BasisFeatures BasisFeatures::gaussian_kernel(std::span<const float> low,
                                             std::span<const float> high, int num_actions,
                                             const GaussianKernelSettings& settings) {
  require(settings.fit_samples >= 2, "gaussian kernel: fit_samples must be >= 2 (got {})",
          settings.fit_samples);
  Pcg64 rng(SeedSequence(settings.seed));
  Eigen::MatrixXd states =
      sample_box(low, high, static_cast<std::size_t>(settings.fit_samples), rng);
  return gaussian_kernel(states, num_actions, settings);
}

BasisFeatures BasisFeatures::gaussian_kernel(const Eigen::MatrixXd& states, int num_actions,
                                             const GaussianKernelSettings& settings) {
  const int k = settings.components;
  require(k >= 2, "gaussian kernel: components must be >= 2 (got {})", k);
  require(settings.kmeans_iterations >= 0, "gaussian kernel: kmeans_iterations must be >= 0");
  BasisFeatures b;
  b.kind_ = Kind::kGaussian;
  b.fit_standardiser(states, num_actions);
  require(states.rows() >= k, "gaussian kernel: {} fit states for {} components", states.rows(), k);
  const Eigen::MatrixXd x =
      (states.rowwise() - b.mean_.transpose()).array().rowwise() / b.scale_.transpose().array();
  const Eigen::Index n = x.rows();
  // Seed independent of the box sampling stream so the two can be varied separately.
  Pcg64 rng(SeedSequence(settings.seed + 0x9e3779b97f4a7c15ULL));

  // k-means++: each next centre drawn with probability proportional to the squared distance.
  Eigen::MatrixXd c(k, x.cols());
  c.row(0) = x.row(static_cast<Eigen::Index>(rng.below(static_cast<uint64_t>(n))));
  Eigen::VectorXd d2 = (x.rowwise() - c.row(0)).rowwise().squaredNorm();
  for (int j = 1; j < k; ++j) {
    double u = rng.uniform() * d2.sum();
    Eigen::Index pick = n - 1;
    for (Eigen::Index r = 0; r < n; ++r) {
      u -= d2[r];
      if (u < 0.0) {
        pick = r;
        break;
      }
    }
    c.row(j) = x.row(pick);
    d2 = d2.cwiseMin((x.rowwise() - c.row(j)).rowwise().squaredNorm());
  }
  // Lloyd iterations until the assignment stops changing.
  std::vector<int> assign(static_cast<std::size_t>(n), -1);
  for (int it = 0; it < settings.kmeans_iterations; ++it) {
    bool changed = false;
    for (Eigen::Index r = 0; r < n; ++r) {
      Eigen::Index best = 0;
      (c.rowwise() - x.row(r)).rowwise().squaredNorm().minCoeff(&best);
      if (assign[static_cast<std::size_t>(r)] != best) {
        assign[static_cast<std::size_t>(r)] = static_cast<int>(best);
        changed = true;
      }
    }
    if (!changed) break;
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, x.cols());
    Eigen::VectorXd count = Eigen::VectorXd::Zero(k);
    for (Eigen::Index r = 0; r < n; ++r) {
      sum.row(assign[static_cast<std::size_t>(r)]) += x.row(r);
      count[assign[static_cast<std::size_t>(r)]] += 1.0;
    }
    for (int j = 0; j < k; ++j)
      if (count[j] > 0.0) c.row(j) = sum.row(j) / count[j];  // an empty cluster keeps its centre
  }
  b.centres_ = c;
  // Median heuristic for the single bandwidth.
  std::vector<double> dist;
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j) dist.push_back((c.row(i) - c.row(j)).norm());
  std::nth_element(dist.begin(), dist.begin() + static_cast<std::ptrdiff_t>(dist.size() / 2),
                   dist.end());
  b.sigma_ = dist[dist.size() / 2];
  require(b.sigma_ > 0.0, "gaussian kernel: the fit states collapse to one point");
  return b;
}

BasisFeatures BasisFeatures::random_fourier(std::span<const float> low, std::span<const float> high,
                                            int num_actions,
                                            const RandomFourierSettings& settings) {
  require(settings.fit_samples >= 2, "random fourier: fit_samples must be >= 2 (got {})",
          settings.fit_samples);
  Pcg64 rng(SeedSequence(settings.seed));
  Eigen::MatrixXd states =
      sample_box(low, high, static_cast<std::size_t>(settings.fit_samples), rng);
  return random_fourier(states, num_actions, settings);
}

BasisFeatures BasisFeatures::random_fourier(const Eigen::MatrixXd& states, int num_actions,
                                            const RandomFourierSettings& settings) {
  require(!settings.gammas.empty(), "random fourier: gammas is empty");
  require(settings.components_per_gamma >= 1, "random fourier: components_per_gamma must be >= 1");
  for (double g : settings.gammas) {
    require(std::isfinite(g) && g > 0.0, "random fourier: gamma must be finite and > 0 (got {})",
            g);
  }
  BasisFeatures b;
  b.kind_ = Kind::kFourier;
  b.fit_standardiser(states, num_actions);
  const Eigen::Index d = states.cols();
  const Eigen::Index per = settings.components_per_gamma;
  const auto total = static_cast<Eigen::Index>(settings.gammas.size()) * per;
  b.weights_.resize(total, d);
  b.offsets_.resize(total);
  b.row_scale_.resize(total);
  Pcg64 rng(SeedSequence(settings.seed + 0x9e3779b97f4a7c15ULL));
  for (std::size_t g = 0; g < settings.gammas.size(); ++g) {
    const double w_std = std::sqrt(2.0 * settings.gammas[g]);  // W ~ N(0, 2 gamma)
    for (Eigen::Index r = 0; r < per; ++r) {
      const Eigen::Index row = static_cast<Eigen::Index>(g) * per + r;
      for (Eigen::Index i = 0; i < d; ++i) b.weights_(row, i) = w_std * rng.normal();
      b.offsets_[row] = rng.uniform(0.0, 2.0 * std::numbers::pi);
      b.row_scale_[row] = std::sqrt(2.0 / static_cast<double>(per));
    }
  }
  return b;
}

int BasisFeatures::state_dim() const {
  return static_cast<int>(kind_ == Kind::kGaussian ? centres_.rows() : weights_.rows());
}

Eigen::VectorXd BasisFeatures::state_features(const Eigen::VectorXd& obs) const {
  require(obs.size() == mean_.size(), "basis features: observation has {} values, expected {}",
          obs.size(), mean_.size());
  require(obs.allFinite(), "basis features: observation has a non-finite value");
  const Eigen::VectorXd x = (obs - mean_).cwiseQuotient(scale_);
  if (kind_ == Kind::kGaussian) {
    const Eigen::VectorXd d2 = (centres_.rowwise() - x.transpose()).rowwise().squaredNorm();
    return (-d2.array() / (2.0 * sigma_ * sigma_)).exp().matrix();
  }
  return row_scale_.cwiseProduct(((weights_ * x + offsets_).array().cos()).matrix());
}

Eigen::VectorXd BasisFeatures::state_features(std::span<const float> obs) const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(obs.size()));
  for (std::size_t i = 0; i < obs.size(); ++i) v[static_cast<Eigen::Index>(i)] = obs[i];
  return state_features(v);
}

Eigen::VectorXd BasisFeatures::features(std::span<const float> obs, int action) const {
  require(action >= 0 && action < num_actions_, "basis features: action {} out of range [0, {})",
          action, num_actions_);
  const Eigen::VectorXd psi = state_features(obs);
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(dim());
  phi.segment(static_cast<Eigen::Index>(action) * psi.size(), psi.size()) = psi;
  return phi;
}

}  // namespace batchirl::irl
