#include "batchirl/irl/lstd_mu.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/irl/feature_expectations.h"

namespace batchirl::irl {
namespace {

void check_map(const FeatureMap& m, const Dataset& data, const char* which) {
  require(m.obs_dim() == data.obs_dim(),
          "lstd-mu: {} '{}' takes {} observation values, data has {}", which, m.name(), m.obs_dim(),
          data.obs_dim());
  require(m.num_actions() == data.num_actions, "lstd-mu: {} '{}' has {} actions, data has {}",
          which, m.name(), m.num_actions(), data.num_actions);
}

// Rows [begin, end) of a row-major float matrix, copied.
RowMatrixF rows(const RowMatrixF& m, int64_t begin, int64_t end) {
  return m.middleRows(static_cast<Eigen::Index>(begin), static_cast<Eigen::Index>(end - begin));
}

void features_checked(const FeatureMap& m, const RowMatrixF& obs, std::span<const int32_t> actions,
                      RowMatrixD& out, const char* which) {
  m.features(obs, actions, out);
  require(out.rows() == obs.rows() && out.cols() == m.dim(),
          "lstd-mu: {} '{}' returned {} x {}, expected {} x {}", which, m.name(), out.rows(),
          out.cols(), obs.rows(), m.dim());
  require(out.allFinite(), "lstd-mu: {} '{}' gave a non-finite feature", which, m.name());
}

// Σ_a p(·,a)·block: the ψ(s,a) of every action, weighted per row.
void expected_features(const FeatureMap& psi, const RowMatrixF& obs, const RowMatrixF& probs,
                       RowMatrixD& out) {
  out = RowMatrixD::Zero(obs.rows(), psi.dim());
  RowMatrixD f;
  std::vector<int32_t> a(static_cast<std::size_t>(obs.rows()));
  for (int b = 0; b < psi.num_actions(); ++b) {
    if ((probs.col(b).array() == 0.0f).all()) continue;
    std::fill(a.begin(), a.end(), b);
    features_checked(psi, obs, a, f, "psi");
    out += (probs.col(b).cast<double>().asDiagonal() * f);
  }
}

}  // namespace

void validate(const LstdMuSettings& s) {
  require(s.gamma >= 0.0 && s.gamma < 1.0, "lstd-mu settings: gamma must be in [0, 1), got {}",
          s.gamma);
  require(std::isfinite(s.ridge) && s.ridge >= 0.0,
          "lstd-mu settings: ridge must be finite and >= 0, got {}", s.ridge);
  require(s.rank_tolerance > 0.0 && s.rank_tolerance < 1.0,
          "lstd-mu settings: rank_tolerance must be in (0, 1), got {}", s.rank_tolerance);
  require(s.chunk_rows >= 1, "lstd-mu settings: chunk_rows must be >= 1, got {}", s.chunk_rows);
}

LstdMuModel::LstdMuModel(std::shared_ptr<const FeatureMap> psi, Eigen::MatrixXd xi, double gamma,
                         LstdMuFitInfo info)
    : psi_(std::move(psi)), xi_(std::move(xi)), gamma_(gamma), info_(info) {
  require(psi_ != nullptr, "lstd-mu model: no basis psi");
  require(xi_.rows() == psi_->dim(), "lstd-mu model: xi has {} rows, psi has {} dimensions",
          xi_.rows(), psi_->dim());
}

RowMatrixD LstdMuModel::mu(const RowMatrixF& obs, std::span<const int32_t> actions) const {
  RowMatrixD f;
  features_checked(*psi_, obs, actions, f, "psi");
  return f * xi_;
}

RowMatrixD LstdMuModel::mu_all(const RowMatrixF& obs) const {
  const int na = num_actions(), d = dim();
  RowMatrixD out(obs.rows(), static_cast<Eigen::Index>(na) * d);
  std::vector<int32_t> a(static_cast<std::size_t>(obs.rows()));
  for (int b = 0; b < na; ++b) {
    std::fill(a.begin(), a.end(), b);
    out.middleCols(static_cast<Eigen::Index>(b) * d, d) = mu(obs, a);
  }
  return out;
}

RowMatrixD LstdMuModel::mu_state(const RowMatrixF& obs, const Policy& pi) const {
  check_policy(pi, "lstd-mu");
  RowMatrixF probs;
  pi.probabilities(obs, probs);
  require(probs.rows() == obs.rows() && probs.cols() == num_actions() && probs.allFinite(),
          "lstd-mu: policy '{}' gave malformed probabilities", pi.name());
  RowMatrixD phi_bar;
  expected_features(*psi_, obs, probs, phi_bar);
  return phi_bar * xi_;
}

LstdMu::LstdMu(const Dataset& data, std::shared_ptr<const FeatureMap> phi,
               std::shared_ptr<const FeatureMap> psi, const LstdMuSettings& settings)
    : data_(data), phi_(std::move(phi)), psi_(psi ? std::move(psi) : phi_), settings_(settings) {
  validate(settings_);
  require(phi_ != nullptr, "lstd-mu: no feature map phi");
  require(data_.num_transitions() > 0, "lstd-mu: the dataset is empty");
  require(data_.action_kind == ActionKind::kDiscrete,
          "lstd-mu: needs discrete actions, the dataset has continuous ones");
  require_next_observations(data_, "lstd-mu");
  check_map(*phi_, data_, "phi");
  check_map(*psi_, data_, "psi");
  const bool same = psi_ == phi_;
  const int dp = psi_->dim(), df = phi_->dim();
  psi_psi_ = Eigen::MatrixXd::Zero(dp, dp);
  psi_phi_ = Eigen::MatrixXd::Zero(dp, df);
  RowMatrixD f_psi, f_phi;
  const int64_t n = data_.num_transitions();
  for (int64_t b = 0; b < n; b += settings_.chunk_rows) {
    const int64_t e = std::min(n, b + settings_.chunk_rows);
    const RowMatrixF obs = rows(data_.observations, b, e);
    std::span<const int32_t> act(data_.actions.data() + b, static_cast<std::size_t>(e - b));
    features_checked(*psi_, obs, act, f_psi, "psi");
    psi_psi_.noalias() += f_psi.transpose() * f_psi;
    if (!same) {
      features_checked(*phi_, obs, act, f_phi, "phi");
      psi_phi_.noalias() += f_psi.transpose() * f_phi;
    }
  }
  if (same) psi_phi_ = psi_psi_;
}

LstdMuModel LstdMu::fit(const Policy& pi) const {
  require(pi.obs_dim() == data_.obs_dim() && pi.num_actions() == data_.num_actions,
          "lstd-mu: policy '{}' ({} obs, {} actions) does not fit the data ({} obs, {} actions)",
          pi.name(), pi.obs_dim(), pi.num_actions(), data_.obs_dim(), data_.num_actions);
  RowMatrixF probs;
  pi.probabilities(data_.next_observations, probs);
  require(probs.rows() == data_.num_transitions() && probs.cols() == data_.num_actions,
          "lstd-mu: policy '{}' gave {} x {} probabilities, expected {} x {}", pi.name(),
          probs.rows(), probs.cols(), data_.num_transitions(), data_.num_actions);
  // A terminal s′ may be anything (zeros, a reset state); its row is never used.
  for (int64_t i = 0; i < data_.num_transitions(); ++i)
    if (data_.terminated[static_cast<std::size_t>(i)]) probs.row(i).setZero();
  return fit_next_probs(probs);
}

LstdMuModel LstdMu::fit_next_probs(const RowMatrixF& next_probs) const {
  const int64_t n = data_.num_transitions();
  const int na = data_.num_actions;
  require(next_probs.rows() == n && next_probs.cols() == na,
          "lstd-mu: next_probs is {} x {}, expected {} x {}", next_probs.rows(), next_probs.cols(),
          n, na);
  // Masked copy: zero at true terminals (only there), validated elsewhere.
  RowMatrixF p = next_probs;
  for (int64_t i = 0; i < n; ++i) {
    if (data_.terminated[static_cast<std::size_t>(i)]) {
      p.row(i).setZero();
      continue;
    }
    const auto row = p.row(i);
    require(row.allFinite() && (row.array() >= 0.0f).all() && std::abs(row.sum() - 1.0f) <= 1e-4f,
            "lstd-mu: next_probs row {} is not a probability distribution (sum {})", i, row.sum());
  }
  const int dp = psi_->dim();
  Eigen::MatrixXd psi_next = Eigen::MatrixXd::Zero(dp, dp);  // Σ ψ ψ′ᵀ
  RowMatrixD f_psi, f_next;
  for (int64_t b = 0; b < n; b += settings_.chunk_rows) {
    const int64_t e = std::min(n, b + settings_.chunk_rows);
    std::span<const int32_t> act(data_.actions.data() + b, static_cast<std::size_t>(e - b));
    features_checked(*psi_, rows(data_.observations, b, e), act, f_psi, "psi");
    expected_features(*psi_, rows(data_.next_observations, b, e), rows(p, b, e), f_next);
    psi_next.noalias() += f_psi.transpose() * f_next;
  }
  Eigen::MatrixXd a = psi_psi_ - settings_.gamma * psi_next;
  a.diagonal().array() += settings_.ridge;

  LstdMuFitInfo info;
  info.transitions = n;
  info.dim_psi = dp;
  info.dim_phi = phi_->dim();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(settings_.rank_tolerance);
  info.rank = static_cast<int>(qr.rank());
  const double r00 = std::abs(qr.matrixR()(0, 0));
  info.pivot_ratio = r00 > 0 ? std::abs(qr.matrixR()(dp - 1, dp - 1)) / r00 : 0.0;
  Eigen::MatrixXd xi;
  if (info.rank == dp) {
    xi = qr.solve(psi_phi_);
  } else {
    // Rank-deficient (e.g. ridge 0 and features no sample excites): the minimum-norm
    // least-squares ξ leaves the unexcited directions at 0 instead of blowing them up.
    info.fallback = true;
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(a);
    cod.setThreshold(settings_.rank_tolerance);
    xi = cod.solve(psi_phi_);
  }
  require(xi.allFinite(), "lstd-mu: the solve gave a non-finite xi (rank {} of {})", info.rank, dp);
  const double bn = psi_phi_.norm();
  info.residual = bn > 0 ? (a * xi - psi_phi_).norm() / bn : 0.0;
  return LstdMuModel(psi_, std::move(xi), settings_.gamma, info);
}

RowMatrixF expert_next_action_probs(const Dataset& data, const Policy* fallback) {
  require(data.action_kind == ActionKind::kDiscrete && data.num_actions > 0,
          "expert next actions: needs discrete actions");
  require_next_observations(data, "expert next actions");
  const int64_t n = data.num_transitions();
  RowMatrixF p = RowMatrixF::Zero(n, data.num_actions);
  // Rows whose next action the data does not show: truncated ends and skipped steps.
  std::vector<int64_t> cut;
  const std::vector<int64_t>& t = data.time_index;
  for (int e = 0; e < data.num_episodes(); ++e) {
    const int64_t b = data.episode_begin(e), end = data.episode_end(e);
    for (int64_t i = b; i + 1 < end; ++i) {
      if (!t.empty() && t[i + 1] != t[i] + 1) {
        cut.push_back(i);
      } else {
        p(i, data.actions[static_cast<std::size_t>(i + 1)]) = 1;
      }
    }
    if (!data.terminated[static_cast<std::size_t>(end - 1)]) cut.push_back(end - 1);
  }
  if (cut.empty()) return p;
  require(fallback != nullptr,
          "expert next actions: {} transitions end by truncation or skip steps, where the data has "
          "no next action; a fallback policy is required",
          cut.size());
  require(fallback->obs_dim() == data.obs_dim() && fallback->num_actions() == data.num_actions,
          "expert next actions: fallback policy '{}' does not fit the data", fallback->name());
  RowMatrixF obs(static_cast<Eigen::Index>(cut.size()), data.obs_dim()), probs;
  for (std::size_t k = 0; k < cut.size(); ++k)
    obs.row(static_cast<Eigen::Index>(k)) = data.next_observations.row(cut[k]);
  fallback->probabilities(obs, probs);
  require(probs.rows() == obs.rows() && probs.cols() == data.num_actions && probs.allFinite(),
          "expert next actions: fallback policy '{}' gave malformed probabilities",
          fallback->name());
  for (std::size_t k = 0; k < cut.size(); ++k)
    p.row(cut[k]) = probs.row(static_cast<Eigen::Index>(k));
  return p;
}

LstdMuEstimator::LstdMuEstimator(const Dataset& train, const Dataset& val,
                                 std::shared_ptr<const FeatureMap> phi,
                                 std::shared_ptr<const FeatureMap> psi,
                                 const LstdMuSettings& settings)
    : MuEstimator(train, val), lstd_(train, std::move(phi), std::move(psi), settings) {}

std::shared_ptr<const MuModel> LstdMuEstimator::fit(const Policy& pi) {
  return std::make_shared<LstdMuModel>(lstd_.fit(pi));
}

const LstdMuModel& LstdMuEstimator::last_model() const {
  return static_cast<const LstdMuModel&>(MuEstimator::last_model());
}

}  // namespace batchirl::irl
