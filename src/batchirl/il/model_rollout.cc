#include "batchirl/il/model_rollout.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl::il {

namespace {

// The batch's z-scored states, at most `points` of them (evenly strided, deterministic).
RowMatrixF support_states(const TrilModel& model, const RowMatrixF& support, int points) {
  const RowMatrixF z = model.normalise(support);
  const Eigen::Index n = z.rows(), keep = std::min<Eigen::Index>(n, std::max(points, 1));
  RowMatrixF out(keep, z.cols());
  for (Eigen::Index i = 0; i < keep; ++i) out.row(i) = z.row(i * n / keep);
  return out;
}

}  // namespace

ModelRolloutResult model_feature_expectations(const TrilModel& model, const FeatureMap& phi,
                                              const Policy& policy, const RowMatrixF& starts,
                                              const RowMatrixF& support,
                                              const ModelRolloutSettings& s) {
  require(model.has_transition_head(),
          "model rollout: the TRIL model has no transition head (lambda = 0)");
  require(s.gamma > 0 && s.gamma < 1, "model rollout: gamma must be in (0, 1), got {}", s.gamma);
  require(s.rollouts >= 1, "model rollout: rollouts must be >= 1, got {}", s.rollouts);
  require(s.tail > 0 && s.tail < 1, "model rollout: tail must be in (0, 1), got {}", s.tail);
  require(s.halt_distance >= 0, "model rollout: halt_distance must be >= 0, got {}",
          s.halt_distance);
  require(starts.rows() >= 1 && starts.cols() == model.obs_dim,
          "model rollout: {} start states of width {}, the model's width is {}", starts.rows(),
          starts.cols(), model.obs_dim);
  require(policy.num_actions() == model.num_actions && phi.num_actions() == model.num_actions,
          "model rollout: policy, features and model disagree on the number of actions");
  const int horizon =
      static_cast<int>(std::ceil(std::log(s.tail) / std::log(s.gamma)));  // γ^horizon < tail
  const bool halting = s.halt_distance > 0;
  RowMatrixF ref;
  if (halting) {
    require(support.rows() >= 1 && support.cols() == model.obs_dim,
            "model rollout: the support set must be non-empty and of width {}", model.obs_dim);
    ref = support_states(model, support, s.support_points);
  }
  const double halt2 = s.halt_distance * s.halt_distance * model.obs_dim;

  const int n = s.rollouts, A = model.num_actions;
  RowMatrixF obs(n, model.obs_dim), probs;
  for (int i = 0; i < n; ++i) obs.row(i) = starts.row(i % starts.rows());
  std::vector<char> alive(n, 1);
  std::vector<int32_t> actions(n);
  std::vector<int> length(n, horizon);
  Pcg64 rng(s.seed);
  Eigen::VectorXd mu = Eigen::VectorXd::Zero(phi.dim());
  RowMatrixD f;
  double discount = 1.0;
  int halted = 0;
  for (int t = 0; t < horizon; ++t) {
    policy.probabilities(obs, probs);
    for (int i = 0; i < n; ++i) {
      // Inverse-CDF draw; every row draws, alive or not, so that one rollout's halt does not
      // shift the others' random streams.
      const double u = rng.uniform();
      double c = 0;
      int a = A - 1;
      for (int k = 0; k < A; ++k) {
        c += probs(i, k);
        if (u < c) {
          a = k;
          break;
        }
      }
      actions[i] = a;
    }
    phi.features(obs, actions, f);
    for (int i = 0; i < n; ++i)
      if (alive[i]) mu += discount * f.row(i).transpose();
    discount *= s.gamma;
    obs = model.predict_next_state(obs, actions);
    if (halting) {
      const RowMatrixF z = model.normalise(obs);
      for (int i = 0; i < n; ++i) {
        if (!alive[i]) continue;
        const float nearest = (ref.rowwise() - z.row(i)).rowwise().squaredNorm().minCoeff();
        if (nearest > halt2) {
          alive[i] = 0;
          length[i] = t + 1;
          ++halted;
        }
      }
    }
  }
  ModelRolloutResult r;
  r.mu = mu / n;
  double total = 0;
  for (int l : length) total += l;
  r.mean_length = total / n;
  r.halted_share = static_cast<double>(halted) / n;
  return r;
}

}  // namespace batchirl::il
