// LSTD-μ (Klein et al. 2011; thesis §3.4.1): feature expectations as d vector-valued LSTD-Q
// problems on a fixed batch. μ^π(s,a) = ξᵀψ(s,a) with
//   ξ = (Σ_i ψ_i(ψ_i − γψ′_i)ᵀ + εI)⁻¹ Σ_i ψ_i φ_iᵀ,   ψ′_i = (1 − terminated_i)·Σ_a′
//   p_i(a′)ψ(s′_i,a′),
// p_i = π(·|s′_i) (the full expectation, not one sample) or, for SCIRL, the expert's next action.
//
// Deliberate choices (against the authors' code, notes §1.8): the bootstrap is zeroed exactly at
// true terminals (their integer mask zeroed rows 0 and 1); truncated transitions bootstrap; no
// noise is added to the estimate. ε is added to the sums (not to means), ε = 0.01 as the authors.
// Solve: column-pivoting Householder QR of the d×d system; if its rank (threshold
// `rank_tolerance`·|R₀₀|) is below d, the minimum-norm least-squares solution by complete
// orthogonal decomposition instead (the authors fell back to numpy lstsq). Both are recorded.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>

#include "batchirl/core/settings.h"
#include "batchirl/core/types.h"
#include "batchirl/data/dataset.h"
#include "batchirl/irl/mu_model.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl::irl {

struct LstdMuSettings {
  double gamma = 0.99;
  double ridge = 0.01;  // ε (authors' model JSON: eps 0.01); 0 is allowed
  // A pivot of R below rank_tolerance·|R₀₀| counts as zero (rank deficiency → fallback).
  double rank_tolerance = 1e-10;
  int64_t chunk_rows = 4096;  // transitions per pass when accumulating the sums (bounds memory)
};
// Throws Error naming the field (gamma ∉ [0,1), ridge < 0, rank_tolerance ∉ (0,1), chunk_rows < 1).
void validate(const LstdMuSettings& s);
BATCHIRL_SETTINGS(LstdMuSettings, gamma, ridge, rank_tolerance, chunk_rows)

struct LstdMuFitInfo {
  int64_t transitions = 0;
  int dim_psi = 0, dim_phi = 0;
  int rank = 0;            // numerical rank of A found by the QR
  bool fallback = false;   // rank < dim_psi: ξ is the minimum-norm least-squares solution
  double pivot_ratio = 0;  // |R_min| / |R₀₀| of the QR: a cheap reciprocal-condition estimate
  double residual = 0;     // ‖Aξ − B‖_F / ‖B‖_F of the solution
};

// μ(s,a) = ξᵀψ(s,a). Holds its basis ψ, so it is self-contained (const, thread-safe).
class LstdMuModel : public MuModel {
 public:
  LstdMuModel(std::shared_ptr<const FeatureMap> psi, Eigen::MatrixXd xi, double gamma,
              LstdMuFitInfo info);
  int num_actions() const override { return psi_->num_actions(); }
  int obs_dim() const override { return psi_->obs_dim(); }
  int dim() const override { return static_cast<int>(xi_.cols()); }  // d of φ
  double gamma() const override { return gamma_; }
  const Eigen::MatrixXd& xi() const { return xi_; }  // dim_psi × dim_phi
  const FeatureMap& psi() const { return *psi_; }
  const std::shared_ptr<const FeatureMap>& psi_ptr() const { return psi_; }
  const LstdMuFitInfo& info() const { return info_; }

  // n × dim: μ(s_i, a_i) = ξᵀψ(s_i, a_i), straight from the basis.
  RowMatrixD mu(const RowMatrixF& obs, std::span<const int32_t> actions) const override;
  // n × (num_actions·dim): μ(s_i, a) in block a.
  RowMatrixD mu_all(const RowMatrixF& obs) const override;
  // (Σ_a π(a|s)ψ(s,a))ᵀξ: linear in ψ, so one product instead of |A|.
  RowMatrixD mu_state(const RowMatrixF& obs, const Policy& pi) const override;

 private:
  std::shared_ptr<const FeatureMap> psi_;
  Eigen::MatrixXd xi_;
  double gamma_;
  LstdMuFitInfo info_;
};

// The sums that do not depend on the policy (Σψψᵀ and Σψφᵀ) are accumulated once here; each fit
// adds the policy's Σψψ′ᵀ and solves. Keeps a reference to data: it must outlive this object.
class LstdMu {
 public:
  // psi = nullptr means ψ = φ. Error for empty or continuous-action data, dimension mismatches
  // (obs_dim, num_actions of data, φ and ψ), non-finite features, or settings out of range
  // (gamma ∉ [0,1), ridge < 0 or non-finite, chunk_rows < 1).
  LstdMu(const Dataset& data, std::shared_ptr<const FeatureMap> phi,
         std::shared_ptr<const FeatureMap> psi = nullptr, const LstdMuSettings& settings = {});
  // ψ′ = Σ_a′ π(a′|s′)ψ(s′,a′). Error if π's dimensions disagree or its rows are not finite.
  LstdMuModel fit(const Policy& pi) const;
  // ψ′_i = Σ_a′ next_probs(i,a′)ψ(s′_i,a′) (rows of terminated transitions are ignored). Error
  // unless next_probs is N × |A| with finite entries ≥ 0 summing to 1 (±1e-4) on the other rows.
  LstdMuModel fit_next_probs(const RowMatrixF& next_probs) const;

  const Dataset& data() const { return data_; }
  const LstdMuSettings& settings() const { return settings_; }
  const std::shared_ptr<const FeatureMap>& psi() const { return psi_; }
  const std::shared_ptr<const FeatureMap>& phi() const { return phi_; }

 private:
  const Dataset& data_;
  std::shared_ptr<const FeatureMap> phi_, psi_;
  LstdMuSettings settings_;
  Eigen::MatrixXd psi_psi_;  // Σ ψψᵀ
  Eigen::MatrixXd psi_phi_;  // Σ ψφᵀ
};

// The expert's next actions as probabilities: row i is onehot(a_{i+1}) inside an episode. On the
// last transition of an episode the data has no next action: terminated → a zero row (no
// bootstrap); truncated → fallback's π(·|s′) (e.g. a BC estimate of the expert). Where the time
// index skips steps (subsampled data) the next stored action is not the one taken at s′, so such
// rows take fallback's π(·|s′) too. Error if some row needs fallback and it is null, or on
// dimension mismatches.
RowMatrixF expert_next_action_probs(const Dataset& data, const Policy* fallback);

// LSTD-μ behind the μ-model interface, with the same data roles as DsfnEstimator: fitted on
// `train`, read out over the first observations of every train and validation episode.
class LstdMuEstimator : public MuEstimator {
 public:
  // Keeps references to train and val.
  LstdMuEstimator(const Dataset& train, const Dataset& val, std::shared_ptr<const FeatureMap> phi,
                  std::shared_ptr<const FeatureMap> psi = nullptr,
                  const LstdMuSettings& settings = {});
  std::shared_ptr<const MuModel> fit(const Policy& pi) override;
  // The last model as an LSTD-μ model (its fit info); Error before the first estimate.
  const LstdMuModel& last_model() const;
  const LstdMu& lstd() const { return lstd_; }

 private:
  LstdMu lstd_;
};

}  // namespace batchirl::irl
