#include "batchirl/irl/feature_expectations.h"

#include <cmath>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl::irl {
namespace {

void check_gamma(double gamma, const char* who) {
  require(std::isfinite(gamma) && gamma >= 0.0 && gamma < 1.0,
          "{}: settings.gamma = {} must be in [0, 1)", who, gamma);
}

void check_fits(const Env& env, const Policy& pi, const FeatureMap& phi) {
  const EnvSpec& spec = env.spec();
  require(pi.obs_dim() == spec.obs_dim && pi.num_actions() == spec.num_actions,
          "monte carlo mu: policy \"{}\" ({} obs, {} actions) does not fit {} ({} obs, {} actions)",
          pi.name(), pi.obs_dim(), pi.num_actions(), spec.id, spec.obs_dim, spec.num_actions);
  require(phi.obs_dim() == spec.obs_dim && phi.num_actions() == spec.num_actions,
          "monte carlo mu: feature map \"{}\" ({} obs, {} actions) does not fit {} ({} obs, {} "
          "actions)",
          phi.name(), phi.obs_dim(), phi.num_actions(), spec.id, spec.obs_dim, spec.num_actions);
}

void check_mc(const MonteCarloSettings& s) {
  check_gamma(s.gamma, "monte carlo mu");
  require(s.horizon >= 0, "monte carlo mu: settings.horizon = {} must be >= 0", s.horizon);
  require(s.rollouts_per_start > 0, "monte carlo mu: settings.rollouts_per_start = {} must be > 0",
          s.rollouts_per_start);
}

// One rollout from the env's current state: Σ_t γ^t φ(s_t,a_t), a_0 = first_action if >= 0.
// A stationary infinite-horizon policy ignores the time limit when horizon > 0.
Eigen::VectorXd rollout_sum(Env& env, const Policy& pi, const FeatureMap& phi, int first_action,
                            const MonteCarloSettings& s, Pcg64& rng) {
  const int obs_dim = env.spec().obs_dim;
  RowMatrixF obs(1, obs_dim), probs;
  RowMatrixD f;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(phi.dim());
  double discount = 1.0;
  for (int t = 0;; ++t) {
    auto o = env.observation();
    for (int i = 0; i < obs_dim; ++i) obs(0, i) = o[i];
    int action = first_action;
    if (t > 0 || first_action < 0) {
      pi.probabilities(obs, probs);
      std::span<const float> row(probs.data(), static_cast<std::size_t>(probs.cols()));
      action = s.stochastic ? sample_index(row, rng) : argmax(row);
    }
    const int32_t a32 = action;
    phi.features(obs, std::span<const int32_t>(&a32, 1), f);
    sum += discount * f.row(0).transpose();
    discount *= s.gamma;
    const StepResult r = env.step(action);
    if (r.terminated) break;
    if (s.horizon == 0 ? r.truncated : t + 1 >= s.horizon) break;
  }
  return sum;
}

// discount · γ^gap, by repeated multiplication as consecutive steps are discounted (so a
// subsampled episode's terms are bit for bit those of the whole one), std::pow for long gaps.
double advance_discount(double discount, double gamma, int64_t gap) {
  if (gap > 4096) return discount * std::pow(gamma, static_cast<double>(gap));
  for (int64_t k = 0; k < gap; ++k) discount *= gamma;
  return discount;
}

}  // namespace

RowMatrixD episode_feature_sums(const Dataset& data, const FeatureMap& phi,
                                const ExpertMuSettings& settings, const MuModel* model,
                                const Policy* policy) {
  check_gamma(settings.gamma, "expert mu");
  require(data.num_episodes() > 0 && data.num_transitions() > 0, "expert mu: data is empty");
  require(data.action_kind == ActionKind::kDiscrete,
          "expert mu: data has continuous actions; the feature map needs discrete actions");
  require(data.obs_dim() == phi.obs_dim() && data.num_actions == phi.num_actions(),
          "expert mu: data ({} obs, {} actions) does not fit feature map \"{}\" ({} obs, {} "
          "actions)",
          data.obs_dim(), data.num_actions, phi.name(), phi.obs_dim(), phi.num_actions());
  const bool bootstrap = settings.mode == ExpertMuMode::kEmpiricalBootstrapped;
  if (bootstrap) {
    require(model != nullptr && policy != nullptr,
            "expert mu: mode kEmpiricalBootstrapped needs a mu model and a policy");
    require(model->dim() == phi.dim() && model->obs_dim() == data.obs_dim() &&
                model->num_actions() == data.num_actions,
            "expert mu: mu model ({} obs, {} actions, dim {}) does not fit the data/feature map "
            "({} obs, {} actions, dim {})",
            model->obs_dim(), model->num_actions(), model->dim(), data.obs_dim(), data.num_actions,
            phi.dim());
    require(std::abs(model->gamma() - settings.gamma) < 1e-12,
            "expert mu: mu model gamma {} differs from settings.gamma {}", model->gamma(),
            settings.gamma);
  }
  RowMatrixD features;
  phi.features(data.observations, data.actions, features);
  require(features.rows() == data.num_transitions() && features.cols() == phi.dim() &&
              features.allFinite(),
          "expert mu: feature map \"{}\" gave malformed or non-finite features", phi.name());
  const int E = data.num_episodes();
  RowMatrixD sums = RowMatrixD::Zero(E, phi.dim());
  std::vector<int> tails;  // episodes whose tail is bootstrapped
  std::vector<double> tail_discount;
  const std::vector<int64_t>& t = data.time_index;  // empty: consecutive steps
  for (int e = 0; e < E; ++e) {
    const int64_t begin = data.episode_begin(e), last = data.episode_end(e) - 1;
    const bool tail = bootstrap && !data.terminated[last];
    // A subsampled episode's kept step stands for the steps skipped after it (φ held constant
    // over its gap), so μ_E estimates the whole episode's sum, as DSFN's μ^π does from the same
    // one-step transitions; the kept terms alone would be ≈ 1/K of it. The last kept step always
    // ends its episode (Dataset invariants: a fragment's end is marked truncated) and covers 1
    // step: a trailing fragment of fewer than K unrecorded steps is not extrapolated.
    double discount = 1.0;  // γ^t with t counted from this episode's own start
    for (int64_t i = begin; i <= last; ++i) {
      // The next transition's step: the following t, or t + 1 past the last one (the tail's s_T).
      const int64_t gap = t.empty() ? 1 : (i < last ? t[i + 1] - t[i] : 1);
      // Σ_{k<gap} γ^k, 1 for consecutive steps.
      const double weight =
          gap == 1 ? 1.0
                   : (1.0 - advance_discount(1.0, settings.gamma, gap)) / (1.0 - settings.gamma);
      sums.row(e) += (discount * weight) * features.row(i);
      discount = advance_discount(discount, settings.gamma, gap);
    }
    if (tail) {
      tails.push_back(e);
      tail_discount.push_back(discount);  // γ^T
    }
  }
  if (!tails.empty()) {
    require_next_observations(data, "expert mu (bootstrapping the truncated episodes' tails)");
    RowMatrixF s_T(static_cast<Eigen::Index>(tails.size()), data.obs_dim());
    for (std::size_t j = 0; j < tails.size(); ++j)
      s_T.row(static_cast<Eigen::Index>(j)) =
          data.next_observations.row(data.episode_end(tails[j]) - 1);
    const RowMatrixD mu_T = model->mu_state(s_T, *policy);
    for (std::size_t j = 0; j < tails.size(); ++j)
      sums.row(tails[j]) += tail_discount[j] * mu_T.row(static_cast<Eigen::Index>(j));
  }
  return sums;
}

Eigen::VectorXd expert_feature_expectations(const Dataset& data, const FeatureMap& phi,
                                            const ExpertMuSettings& settings, const MuModel* model,
                                            const Policy* policy) {
  return episode_feature_sums(data, phi, settings, model, policy).colwise().mean().transpose();
}

Eigen::VectorXd monte_carlo_mu_from_seeds(Env& env, const Policy& pi, const FeatureMap& phi,
                                          std::span<const uint64_t> reset_seeds,
                                          const MonteCarloSettings& settings) {
  check_mc(settings);
  check_fits(env, pi, phi);
  require(!reset_seeds.empty(), "monte carlo mu: no reset seeds");
  Pcg64 rng(settings.seed);
  Eigen::VectorXd total = Eigen::VectorXd::Zero(phi.dim());
  for (uint64_t seed : reset_seeds)
    for (int r = 0; r < settings.rollouts_per_start; ++r) {
      env.reset(seed);
      total += rollout_sum(env, pi, phi, -1, settings, rng);
    }
  return total / static_cast<double>(reset_seeds.size() * settings.rollouts_per_start);
}

Eigen::VectorXd monte_carlo_mu_from_states(Env& env, const Policy& pi, const FeatureMap& phi,
                                           const RowMatrixD& states,
                                           const MonteCarloSettings& settings) {
  check_mc(settings);
  check_fits(env, pi, phi);
  require(states.rows() > 0, "monte carlo mu: no start states");
  Pcg64 rng(settings.seed);
  Eigen::VectorXd total = Eigen::VectorXd::Zero(phi.dim());
  std::vector<double> st(static_cast<std::size_t>(states.cols()));
  for (Eigen::Index i = 0; i < states.rows(); ++i)
    for (int r = 0; r < settings.rollouts_per_start; ++r) {
      for (Eigen::Index j = 0; j < states.cols(); ++j) st[j] = states(i, j);
      env.set_state(st, 0);
      total += rollout_sum(env, pi, phi, -1, settings, rng);
    }
  return total / static_cast<double>(states.rows() * settings.rollouts_per_start);
}

RowMatrixD monte_carlo_mu_sa(Env& env, const Policy& pi, const FeatureMap& phi,
                             const RowMatrixD& states, std::span<const int32_t> actions,
                             const MonteCarloSettings& settings) {
  check_mc(settings);
  check_fits(env, pi, phi);
  require(static_cast<Eigen::Index>(actions.size()) == states.rows(),
          "monte carlo mu: {} actions for {} states", actions.size(), states.rows());
  Pcg64 rng(settings.seed);
  RowMatrixD out = RowMatrixD::Zero(states.rows(), phi.dim());
  std::vector<double> st(static_cast<std::size_t>(states.cols()));
  for (Eigen::Index i = 0; i < states.rows(); ++i) {
    require(actions[i] >= 0 && actions[i] < env.spec().num_actions,
            "monte carlo mu: actions[{}] = {} outside [0, {})", i, actions[i],
            env.spec().num_actions);
    for (int r = 0; r < settings.rollouts_per_start; ++r) {
      for (Eigen::Index j = 0; j < states.cols(); ++j) st[j] = states(i, j);
      env.set_state(st, 0);
      out.row(i) += rollout_sum(env, pi, phi, actions[i], settings, rng).transpose();
    }
  }
  return out / static_cast<double>(settings.rollouts_per_start);
}

}  // namespace batchirl::irl
