#include "batchirl/il/mmd_reward.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "batchirl/core/error.h"

namespace batchirl::il {

void validate(const MmdRewardSettings& s) {
  require(s.bandwidth_refresh >= 1, "bandwidth_refresh: must be >= 1, got {}", s.bandwidth_refresh);
  require(s.data_subsample >= 1, "data_subsample: must be >= 1, got {}", s.data_subsample);
  require(s.log_margin > 0 && std::isfinite(s.log_margin), "log_margin: must be > 0, got {}",
          s.log_margin);
  require(s.median_max_points >= 2, "median_max_points: must be >= 2, got {}", s.median_max_points);
  require(s.block_rows >= 1, "block_rows: must be >= 1, got {}", s.block_rows);
}

namespace {

// Mean and std per column (population std, as the authors' Standardizer); std 1 where constant,
// so a constant dimension stays finite (it becomes 0 after centring).
void column_stats(const RowMatrixD& x, Eigen::RowVectorXd& mean, Eigen::RowVectorXd& std) {
  mean = x.colwise().mean();
  std = ((x.rowwise() - mean).array().square().colwise().mean()).sqrt();
  for (Eigen::Index j = 0; j < std.size(); ++j)
    if (!(std[j] > 1e-12)) std[j] = 1.0;
}

RowMatrixD box_values(const ActionBatch& a) { return a.values.cast<double>(); }

// Rows of x at the given indices.
RowMatrixD rows_at(const RowMatrixD& x, const std::vector<Eigen::Index>& idx) {
  RowMatrixD out(static_cast<Eigen::Index>(idx.size()), x.cols());
  for (std::size_t i = 0; i < idx.size(); ++i)
    out.row(static_cast<Eigen::Index>(i)) = x.row(idx[i]);
  return out;
}

// At most k distinct row indices of n, uniformly without replacement (all of them if n ≤ k).
std::vector<Eigen::Index> choose_rows(Eigen::Index n, Eigen::Index k, Pcg64& rng) {
  std::vector<Eigen::Index> idx(static_cast<std::size_t>(n));
  std::iota(idx.begin(), idx.end(), Eigen::Index{0});
  if (n <= k) return idx;
  // Partial Fisher-Yates: the first k entries become a uniform sample.
  for (Eigen::Index i = 0; i < k; ++i) {
    const auto j = i + static_cast<Eigen::Index>(rng.below(static_cast<uint64_t>(n - i)));
    std::swap(idx[i], idx[j]);
  }
  idx.resize(static_cast<std::size_t>(k));
  return idx;
}

// 1 / the median of d's entries (reordered in place), as np.median. Error if it is 0.
double median_of_inverse(RowMatrixD& d) {
  const Eigen::Index n = d.size();
  require(n > 0, "median heuristic: empty sample");
  double* p = d.data();
  // np.median: the middle value, or the mean of the two middle values for an even count.
  std::nth_element(p, p + n / 2, p + n);
  double med = p[n / 2];
  if (n % 2 == 0) med = 0.5 * (med + *std::max_element(p, p + n / 2));
  require(med > 0, "median heuristic: the median squared distance is 0 (identical points)");
  return 1.0 / med;
}

// Rows of x at the given indices, groups with them.
GroupedFeatures rows_at(const GroupedFeatures& x, const std::vector<Eigen::Index>& idx) {
  GroupedFeatures out;
  out.u = rows_at(x.u, idx);
  out.groups = x.groups;
  for (Eigen::Index i : idx) out.group.push_back(x.group[static_cast<std::size_t>(i)]);
  return out;
}

// The indices of x's rows in group a.
std::vector<Eigen::Index> rows_of_group(const GroupedFeatures& x, int a) {
  std::vector<Eigen::Index> idx;
  for (std::size_t i = 0; i < x.group.size(); ++i)
    if (x.group[i] == a) idx.push_back(static_cast<Eigen::Index>(i));
  return idx;
}

void require_same_layout(const GroupedFeatures& x, const GroupedFeatures& y, const char* who) {
  require(x.groups == y.groups && x.u.cols() == y.u.cols(),
          "{}: {} groups of {} columns against {} of {}", who, x.groups, x.u.cols(), y.groups,
          y.u.cols());
  require(static_cast<Eigen::Index>(x.group.size()) == x.rows() &&
              static_cast<Eigen::Index>(y.group.size()) == y.rows(),
          "{}: a group per row is needed", who);
}

// Sum over the block's entries of mean_σ exp(−σ·s), row by row into row_sums.
void add_kernel_rows(const RowMatrixD& s, const std::vector<double>& sigmas, Eigen::Index row0,
                     Eigen::VectorXd& row_sums) {
  const double inv = 1.0 / static_cast<double>(sigmas.size());
  for (Eigen::Index i = 0; i < s.rows(); ++i) {
    double acc = 0;
    for (double sigma : sigmas) acc += (-sigma * s.row(i).array()).exp().sum();
    row_sums[row0 + i] += acc * inv;
  }
}

}  // namespace

MmdFeatures::MmdFeatures(const RowMatrixF& expert_obs, const ActionBatch& expert_actions,
                         const ActionSpace& space)
    : space_(space) {
  require(expert_obs.rows() > 0, "MMD features: no expert observations");
  require(expert_actions.size() == expert_obs.rows(),
          "MMD features: {} expert actions for {} observations", expert_actions.size(),
          expert_obs.rows());
  column_stats(expert_obs.cast<double>(), obs_mean_, obs_std_);
  const int d = static_cast<int>(expert_obs.cols());
  if (space.is_discrete()) {
    require(space.n() >= 1, "MMD features: no actions");
    dim_ = space.n() * 2 * d + 1;
  } else {
    require(expert_actions.kind == ActionKind::kContinuous &&
                expert_actions.values.cols() == space.dim(),
            "MMD features: expert actions are not {}-dimensional Box actions", space.dim());
    column_stats(box_values(expert_actions), act_mean_, act_std_);
    dim_ = d + space.dim() + 1;
  }
}

RowMatrixD MmdFeatures::operator()(const RowMatrixF& obs, const ActionBatch& actions) const {
  const Eigen::Index n = obs.rows();
  const int d = obs_dim();
  require(obs.cols() == d, "MMD features: observations have {} columns, the expert's {}",
          obs.cols(), d);
  require(actions.size() == n, "MMD features: {} actions for {} observations", actions.size(), n);
  const RowMatrixD z =
      (obs.cast<double>().rowwise() - obs_mean_).array().rowwise() / obs_std_.array();
  RowMatrixD f = RowMatrixD::Zero(n, dim_);
  f.col(dim_ - 1).setOnes();
  if (space_.is_discrete()) {
    require(actions.kind == ActionKind::kDiscrete, "MMD features: expected discrete actions");
    for (Eigen::Index i = 0; i < n; ++i) {
      const int a = actions.indices[static_cast<std::size_t>(i)];
      require(a >= 0 && a < space_.n(), "MMD features: action {} out of range [0, {})", a,
              space_.n());
      const Eigen::Index off = Eigen::Index{a} * 2 * d;
      f.row(i).segment(off, d) = z.row(i);
      f.row(i).segment(off + d, d) = (0.01 * z.row(i).array()).square().matrix();
    }
  } else {
    require(actions.kind == ActionKind::kContinuous && actions.values.cols() == space_.dim(),
            "MMD features: expected {}-dimensional Box actions", space_.dim());
    f.leftCols(d) = z;
    f.middleCols(d, space_.dim()) =
        (box_values(actions).rowwise() - act_mean_).array().rowwise() / act_std_.array();
  }
  return f;
}

GroupedFeatures MmdFeatures::grouped(const RowMatrixF& obs, const ActionBatch& actions) const {
  GroupedFeatures g;
  const auto n = obs.rows();
  if (!space_.is_discrete()) {
    g.u = (*this)(obs, actions) / static_cast<double>(dim_);  // as the dense rows, exactly
    g.group.assign(static_cast<std::size_t>(n), 0);
    return g;
  }
  const int d = obs_dim();
  require(obs.cols() == d, "MMD features: observations have {} columns, the expert's {}",
          obs.cols(), d);
  require(actions.size() == n, "MMD features: {} actions for {} observations", actions.size(), n);
  require(actions.kind == ActionKind::kDiscrete, "MMD features: expected discrete actions");
  const RowMatrixD z =
      (obs.cast<double>().rowwise() - obs_mean_).array().rowwise() / obs_std_.array();
  g.u.resize(n, 2 * d);
  g.u.leftCols(d) = z;
  g.u.rightCols(d) = (0.01 * z.array()).square().matrix();
  g.u /= static_cast<double>(dim_);
  g.groups = space_.n();
  g.group.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    const int a = actions.indices[static_cast<std::size_t>(i)];
    require(a >= 0 && a < space_.n(), "MMD features: action {} out of range [0, {})", a,
            space_.n());
    g.group[static_cast<std::size_t>(i)] = a;
  }
  return g;
}

RowMatrixD squared_distances(const RowMatrixD& x, const RowMatrixD& y, int block_rows) {
  require(x.cols() == y.cols(), "squared distances: {} and {} columns", x.cols(), y.cols());
  const Eigen::VectorXd xx = x.rowwise().squaredNorm();
  const Eigen::RowVectorXd yy = y.rowwise().squaredNorm().transpose();
  RowMatrixD out(x.rows(), y.rows());
  for (Eigen::Index r0 = 0; r0 < x.rows(); r0 += block_rows) {
    const Eigen::Index rows = std::min<Eigen::Index>(block_rows, x.rows() - r0);
    auto blk = out.middleRows(r0, rows);
    blk.noalias() = -2.0 * x.middleRows(r0, rows) * y.transpose();
    blk.colwise() += xx.segment(r0, rows);
    blk.rowwise() += yy;
    blk = blk.cwiseMax(0.0);
  }
  return out;
}

namespace {

// Σ_j k(x_i, y_j) for every row i of x, block by block.
Eigen::VectorXd kernel_row_sums(const RowMatrixD& x, const RowMatrixD& y,
                                const std::vector<double>& sigmas, int block_rows) {
  require(!sigmas.empty(), "kernel: no bandwidths");
  require(x.cols() == y.cols(), "kernel: {} and {} columns", x.cols(), y.cols());
  require(y.rows() > 0, "kernel: empty second sample");
  const Eigen::VectorXd xx = x.rowwise().squaredNorm();
  const Eigen::RowVectorXd yy = y.rowwise().squaredNorm().transpose();
  Eigen::VectorXd sums = Eigen::VectorXd::Zero(x.rows());
  // Blocks of block_rows × block_rows keep the scratch in cache whatever N and M are.
  RowMatrixD s;
  for (Eigen::Index c0 = 0; c0 < y.rows(); c0 += block_rows) {
    const Eigen::Index cols = std::min<Eigen::Index>(block_rows, y.rows() - c0);
    const auto yb = y.middleRows(c0, cols);
    for (Eigen::Index r0 = 0; r0 < x.rows(); r0 += block_rows) {
      const Eigen::Index rows = std::min<Eigen::Index>(block_rows, x.rows() - r0);
      s.resize(rows, cols);
      s.noalias() = -2.0 * x.middleRows(r0, rows) * yb.transpose();
      s.colwise() += xx.segment(r0, rows);
      s.rowwise() += yy.segment(c0, cols);
      s = s.cwiseMax(0.0);
      add_kernel_rows(s, sigmas, r0, sums);
    }
  }
  return sums;
}

}  // namespace

Eigen::VectorXd kernel_row_means(const RowMatrixD& x, const RowMatrixD& y,
                                 const std::vector<double>& sigmas, int block_rows) {
  return kernel_row_sums(x, y, sigmas, block_rows) / static_cast<double>(y.rows());
}

double mmd2_biased(const RowMatrixD& x, const RowMatrixD& y, const std::vector<double>& sigmas,
                   int block_rows) {
  return kernel_row_means(x, x, sigmas, block_rows).mean() -
         2 * kernel_row_means(x, y, sigmas, block_rows).mean() +
         kernel_row_means(y, y, sigmas, block_rows).mean();
}

double median_bandwidth(const RowMatrixD& x, const RowMatrixD& y, int max_points, Pcg64& rng,
                        int block_rows) {
  const RowMatrixD xs = rows_at(x, choose_rows(x.rows(), max_points, rng));
  const RowMatrixD ys = rows_at(y, choose_rows(y.rows(), max_points, rng));
  RowMatrixD d = squared_distances(xs, ys, block_rows);
  return median_of_inverse(d);
}

RowMatrixD squared_distances(const GroupedFeatures& x, const GroupedFeatures& y, int block_rows) {
  require_same_layout(x, y, "squared distances");
  if (x.groups == 1) return squared_distances(x.u, y.u, block_rows);
  const Eigen::VectorXd xx = x.u.rowwise().squaredNorm(), yy = y.u.rowwise().squaredNorm();
  RowMatrixD out = xx.replicate(1, y.rows());
  out.rowwise() += yy.transpose();
  for (int a = 0; a < x.groups; ++a) {
    const std::vector<Eigen::Index> ix = rows_of_group(x, a), iy = rows_of_group(y, a);
    if (ix.empty() || iy.empty()) continue;
    const RowMatrixD dot = rows_at(x.u, ix) * rows_at(y.u, iy).transpose();
    for (std::size_t p = 0; p < ix.size(); ++p)
      for (std::size_t q = 0; q < iy.size(); ++q)
        out(ix[p], iy[q]) -= 2.0 * dot(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(q));
  }
  return out.cwiseMax(0.0);
}

Eigen::VectorXd kernel_row_means(const GroupedFeatures& x, const GroupedFeatures& y,
                                 const std::vector<double>& sigmas, int block_rows) {
  require_same_layout(x, y, "kernel");
  if (x.groups == 1) return kernel_row_means(x.u, y.u, sigmas, block_rows);
  require(!sigmas.empty(), "kernel: no bandwidths");
  require(y.rows() > 0, "kernel: empty second sample");
  const double inv = 1.0 / static_cast<double>(sigmas.size());
  const Eigen::VectorXd xx = x.u.rowwise().squaredNorm(), yy = y.u.rowwise().squaredNorm();
  // Pairs of different groups: exp(−σ(‖x‖² + ‖y‖²)) factors, so Σ over group b of y is one sum.
  const auto groups = static_cast<Eigen::Index>(x.groups);
  const auto ns = static_cast<Eigen::Index>(sigmas.size());
  Eigen::MatrixXd e_y = Eigen::MatrixXd::Zero(groups, ns);  // Σ_{j ∈ b} exp(−σ_s ‖y_j‖²)
  for (Eigen::Index j = 0; j < y.rows(); ++j)
    for (Eigen::Index k = 0; k < ns; ++k)
      e_y(y.group[static_cast<std::size_t>(j)], k) += std::exp(-sigmas[k] * yy[j]);
  Eigen::VectorXd sums(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const int g = x.group[static_cast<std::size_t>(i)];
    double acc = 0;
    for (Eigen::Index k = 0; k < ns; ++k) {
      double other = 0;
      for (Eigen::Index b = 0; b < groups; ++b)
        if (b != g) other += e_y(b, k);
      acc += std::exp(-sigmas[k] * xx[i]) * other;
    }
    sums[i] = acc * inv;
  }
  // Same-group pairs: the dense blocked form on that group's rows alone.
  for (int a = 0; a < x.groups; ++a) {
    const std::vector<Eigen::Index> ix = rows_of_group(x, a), iy = rows_of_group(y, a);
    if (ix.empty() || iy.empty()) continue;
    const Eigen::VectorXd same =
        kernel_row_sums(rows_at(x.u, ix), rows_at(y.u, iy), sigmas, block_rows);
    for (std::size_t p = 0; p < ix.size(); ++p) sums[ix[p]] += same[static_cast<Eigen::Index>(p)];
  }
  return sums / static_cast<double>(y.rows());
}

double median_bandwidth(const GroupedFeatures& x, const GroupedFeatures& y, int max_points,
                        Pcg64& rng, int block_rows) {
  require_same_layout(x, y, "median heuristic");
  if (x.groups == 1) return median_bandwidth(x.u, y.u, max_points, rng, block_rows);
  const GroupedFeatures xs = rows_at(x, choose_rows(x.rows(), max_points, rng));
  const GroupedFeatures ys = rows_at(y, choose_rows(y.rows(), max_points, rng));
  RowMatrixD d = squared_distances(xs, ys, block_rows);
  return median_of_inverse(d);
}

void squash_rewards(std::vector<double>& r, bool favor_zero_expert_reward, bool log_reward,
                    double log_margin) {
  if (r.empty()) return;
  const auto [lo, hi] = std::minmax_element(r.begin(), r.end());
  const double rmax = std::max(0.0, *hi), rmin = std::min(0.0, *lo);
  const double m = (rmax - rmin) * log_margin;
  const double range = rmax - rmin + m;
  for (double& v : r) {
    if (!log_reward) {
      v = favor_zero_expert_reward ? v - rmax : v - rmin;
    } else if (range == 0) {
      v = 0;  // every reward 0: log(0/0) would be NaN
    } else if (favor_zero_expert_reward) {
      v = std::log((v - rmin + m) / range);
    } else {
      v = -std::log((rmax - v + m) / range);
    }
  }
}

SubsampledExpert subsample_expert(const Dataset& expert, int every, Pcg64& rng) {
  require(every >= 1, "subsample: every must be >= 1");
  std::vector<Eigen::Index> rows;
  for (int e = 0; e < expert.num_episodes(); ++e) {
    const int64_t start = expert.episode_begin(e) + static_cast<int64_t>(rng.below(every));
    for (int64_t t = start; t < expert.episode_end(e); t += every) rows.push_back(t);
  }
  SubsampledExpert out;
  out.obs.resize(static_cast<Eigen::Index>(rows.size()), expert.obs_dim());
  const bool discrete = expert.action_kind == ActionKind::kDiscrete;
  out.actions.kind = expert.action_kind;
  if (!discrete) out.actions.values.resize(out.obs.rows(), expert.act_dim());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    out.obs.row(k) = expert.observations.row(rows[i]);
    if (discrete)
      out.actions.indices.push_back(expert.actions[static_cast<std::size_t>(rows[i])]);
    else
      out.actions.values.row(k) = expert.continuous_actions.row(rows[i]);
  }
  return out;
}

namespace {

SubsampledExpert checked_subsample(const Dataset& expert, const ActionSpace& space,
                                   const MmdRewardSettings& settings) {
  validate(settings);
  require(expert.num_transitions() > 0, "GMMIL: the expert data has no transitions");
  require(
      expert.action_space().is_discrete() == space.is_discrete() &&
          (space.is_discrete() ? expert.num_actions == space.n() : expert.act_dim() == space.dim()),
      "GMMIL: the expert data's actions ({}) do not fit the action space {}",
      expert.action_space().describe(), space.describe());
  Pcg64 rng(settings.seed);
  return subsample_expert(expert, settings.data_subsample, rng);
}

// A generator for call `call`'s draws, independent of every other call's.
Pcg64 call_rng(uint64_t seed, int call) {
  const std::array<uint32_t, 4> words{static_cast<uint32_t>(seed),
                                      static_cast<uint32_t>(seed >> 32),
                                      static_cast<uint32_t>(call), 0x6d6d64u};
  return Pcg64(SeedSequence(words));
}

}  // namespace

MmdReward::MmdReward(const Dataset& expert, const ActionSpace& space,
                     const MmdRewardSettings& settings)
    : MmdReward(checked_subsample(expert, space, settings), space, settings) {}

MmdReward::MmdReward(SubsampledExpert sub, const ActionSpace& space,
                     const MmdRewardSettings& settings)
    : settings_(settings), features_(sub.obs, sub.actions, space) {
  expert_ = features_.grouped(sub.obs, sub.actions);
  Pcg64 rng = call_rng(settings_.seed, -1);
  sigmas_[1] =
      median_bandwidth(expert_, expert_, settings_.median_max_points, rng, settings_.block_rows);
}

void MmdReward::refresh_expert_term() {
  kee_mean_ = kernel_row_means(expert_, expert_, sigmas_, settings_.block_rows).mean();
}

void MmdReward::restore(const State& s) {
  require(s.calls >= 0 && (s.calls == 0 || s.sigma_pi > 0) && s.last_positive_mmd2 > 0,
          "GMMIL: invalid saved MMD reward state");
  calls_ = s.calls;
  sigmas_[0] = s.sigma_pi;
  last_positive_mmd2_ = s.last_positive_mmd2;
  if (calls_ > 0) refresh_expert_term();
}

void MmdReward::operator()(const RowMatrixF& obs, const ActionBatch& actions,
                           std::vector<double>& rewards) {
  const GroupedFeatures f = features_.grouped(obs, actions);
  const Eigen::Index n = f.rows();
  require(n > 0, "GMMIL: empty batch");
  if (calls_ % settings_.bandwidth_refresh == 0) {
    // σ_π from M policy points against the expert's, as the authors' _get_median_bandwidth.
    Pcg64 rng = call_rng(settings_.seed, calls_);
    const GroupedFeatures pts = rows_at(f, choose_rows(n, expert_.rows(), rng));
    sigmas_[0] =
        median_bandwidth(pts, expert_, settings_.median_max_points, rng, settings_.block_rows);
    refresh_expert_term();
  }
  ++calls_;
  const Eigen::VectorXd k_pp = kernel_row_means(f, f, sigmas_, settings_.block_rows);
  const Eigen::VectorXd k_pe = kernel_row_means(f, expert_, sigmas_, settings_.block_rows);
  mmd2_ = k_pp.mean() - 2 * k_pe.mean() + kee_mean_;
  if (mmd2_ > 0) last_positive_mmd2_ = mmd2_;
  const double scale = 1.0 / std::sqrt(last_positive_mmd2_);
  rewards.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i)
    rewards[static_cast<std::size_t>(i)] = -(k_pp[i] - k_pe[i]) * scale;
  squash_rewards(rewards, settings_.favor_zero_expert_reward, settings_.log_reward,
                 settings_.log_margin);
}

}  // namespace batchirl::il
