// The μ-model interface: the feature expectations μ^π(s,a) = E_π[Σ_t γ^t φ(s_t,a_t) | s_0 = s,
// a_0 = a] of one fixed policy π, fitted from a batch alone. Batch apprenticeship learning compares
// μ^π with μ_E through it, μ_E's truncation tail is bootstrapped through it, and SCIRL reads the
// expert's μ from it. DSFN (irl/dsfn.h) and LSTD-μ (irl/lstd_mu.h) implement it.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>

#include "batchirl/core/types.h"
#include "batchirl/data/dataset.h"
#include "batchirl/rl/policy.h"

namespace batchirl::irl {

class MuModel {
 public:
  virtual ~MuModel() = default;
  virtual int obs_dim() const = 0;
  virtual int num_actions() const = 0;
  virtual int dim() const = 0;  // d of φ
  virtual double gamma() const = 0;
  // n × (num_actions·d): μ(s_i, a) for every action a, in column block a.
  virtual RowMatrixD mu_all(const RowMatrixF& obs) const = 0;
  // n × d: μ(s_i, a_i) (default: the blocks of mu_all). Error for an action out of range.
  virtual RowMatrixD mu(const RowMatrixF& obs, std::span<const int32_t> actions) const;
  // n × d: Σ_a π(a|s_i)·μ(s_i, a). The default sums the blocks of mu_all; a model linear in its
  // basis overrides it with the equivalent (Σ_a π ψ)ᵀξ, |A| times cheaper. Error if π does not
  // fit the model or gives malformed probabilities.
  virtual RowMatrixD mu_state(const RowMatrixF& obs, const Policy& pi) const;
  // μ^π: the mean over the rows of initial_obs (uniform weights) of mu_state.
  Eigen::VectorXd mu_of_policy(const RowMatrixF& initial_obs, const Policy& pi) const;

 protected:
  // Error unless pi has this model's obs_dim and num_actions (who names the model in messages).
  void check_policy(const Policy& pi, const char* who) const;
};

// Every episode's first observation (E × obs_dim), the empirical start states for μ^π. For a
// dataset of fragments these are the fragments' first states, which is all the data offers.
RowMatrixF episode_initial_observations(const Dataset& data);

// Fits μ-models of policies from one batch — `train` to fit, `validation` for the estimator's own
// stopping rule — and reads μ^π out over the first observation of every train and validation
// episode. Keeps references: train and validation must outlive it.
class MuEstimator {
 public:
  MuEstimator(const Dataset& train, const Dataset& validation);
  virtual ~MuEstimator() = default;
  // A μ-model of pi (the estimator's own settings and seed).
  virtual std::shared_ptr<const MuModel> fit(const Policy& pi) = 0;
  // fit(pi), kept as last_model(), read out over the start states.
  Eigen::VectorXd estimate(const Policy& pi);
  // The model of the last estimate(); Error before the first.
  const MuModel& last_model() const;
  std::shared_ptr<const MuModel> last_model_ptr() const { return last_; }
  const RowMatrixF& initial_observations() const { return initial_obs_; }

 protected:
  const Dataset& train_;
  const Dataset& validation_;

 private:
  RowMatrixF initial_obs_;
  std::shared_ptr<const MuModel> last_;
};

}  // namespace batchirl::irl
