#include "batchirl/irl/mu_model.h"

#include "batchirl/core/error.h"

namespace batchirl::irl {

void MuModel::check_policy(const Policy& pi, const char* who) const {
  require(pi.num_actions() == num_actions() && pi.obs_dim() == obs_dim(),
          "{}: policy \"{}\" ({} obs, {} actions) does not fit the model ({} obs, {} actions)", who,
          pi.name(), pi.obs_dim(), pi.num_actions(), obs_dim(), num_actions());
}

RowMatrixD MuModel::mu(const RowMatrixF& obs, std::span<const int32_t> actions) const {
  require(static_cast<Eigen::Index>(actions.size()) == obs.rows(),
          "mu model: {} actions for {} observations", actions.size(), obs.rows());
  const int d = dim(), na = num_actions();
  RowMatrixD all = mu_all(obs);
  RowMatrixD out(obs.rows(), d);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    require(actions[i] >= 0 && actions[i] < na, "mu model: actions[{}] = {} outside [0, {})", i,
            actions[i], na);
    out.row(i) = all.row(i).segment(static_cast<Eigen::Index>(actions[i]) * d, d);
  }
  return out;
}

RowMatrixD MuModel::mu_state(const RowMatrixF& obs, const Policy& pi) const {
  check_policy(pi, "mu model");
  const int d = dim(), na = num_actions();
  RowMatrixD all = mu_all(obs);
  RowMatrixF probs;
  pi.probabilities(obs, probs);
  require(probs.rows() == obs.rows() && probs.cols() == na && probs.allFinite(),
          "mu model: policy \"{}\" gave malformed or non-finite probabilities", pi.name());
  RowMatrixD out = RowMatrixD::Zero(obs.rows(), d);
  for (Eigen::Index i = 0; i < obs.rows(); ++i)
    for (int a = 0; a < na; ++a)
      out.row(i) += static_cast<double>(probs(i, a)) * all.row(i).segment(a * d, d);
  return out;
}

Eigen::VectorXd MuModel::mu_of_policy(const RowMatrixF& initial_obs, const Policy& pi) const {
  require(initial_obs.rows() > 0, "mu model: no initial observations to read mu out over");
  return mu_state(initial_obs, pi).colwise().mean().transpose();
}

RowMatrixF episode_initial_observations(const Dataset& data) {
  RowMatrixF out(data.num_episodes(), data.obs_dim());
  for (int e = 0; e < data.num_episodes(); ++e)
    out.row(e) = data.observations.row(data.episode_begin(e));
  return out;
}

MuEstimator::MuEstimator(const Dataset& train, const Dataset& validation)
    : train_(train), validation_(validation) {
  require(train.num_episodes() > 0, "mu estimator: the train split is empty");
  const RowMatrixF a = episode_initial_observations(train);
  if (validation.num_transitions() == 0) {
    initial_obs_ = a;
    return;
  }
  require(validation.obs_dim() == train.obs_dim(),
          "mu estimator: validation data has {} observation values, train has {}",
          validation.obs_dim(), train.obs_dim());
  const RowMatrixF b = episode_initial_observations(validation);
  initial_obs_.resize(a.rows() + b.rows(), a.cols());
  initial_obs_ << a, b;
}

Eigen::VectorXd MuEstimator::estimate(const Policy& pi) {
  last_ = fit(pi);
  return last_->mu_of_policy(initial_obs_, pi);
}

const MuModel& MuEstimator::last_model() const {
  require(last_ != nullptr, "mu estimator: no model fitted yet");
  return *last_;
}

}  // namespace batchirl::irl
