#include "batchirl/methods/lstd_mu_method.h"

#include <vector>

#include "batchirl/irl/feature_expectations.h"
#include "batchirl/irl/lstd_mu.h"
#include "batchirl/methods/baseline_features.h"

namespace batchirl {

MethodResult run_lstd_mu(const MethodContext& ctx) {
  const IrlConfig& config = ctx.config;
  // dataset → π0 (BC) and φ (basis).
  const Pi0 pi0 = baseline_pi0_stage(ctx);
  const BaselineFeatures features = baseline_features_stage(ctx, pi0);
  const FeatureMap& phi = *features.phi;

  // φ → μ-model (LSTD-μ); (1−γ)μ enters max-margin, as for DSFN.
  const irl::LstdMuSettings& lstd = config.baseline.lstd;
  irl::LstdMuEstimator estimator(ctx.split.train, ctx.split.validation, features.phi, nullptr,
                                 lstd);
  const double scale = 1.0 - lstd.gamma;
  const Eigen::VectorXd mu0 = scale * estimator.estimate(*pi0.policy);
  const irl::LstdMuFitInfo info0 = estimator.last_model().info();
  BatchAlProblem problem;
  problem.expert_episodes =
      scale * irl::episode_feature_sums(ctx.data, phi, {lstd.gamma, config.expert_mu},
                                        &estimator.last_model(), pi0.policy.get());
  problem.mu_expert = problem.expert_episodes.colwise().mean().transpose();
  const Eigen::VectorXd& mu_expert = problem.mu_expert;
  ctx.log("lstd-mu of pi0: rank {}/{}{}, pivot ratio {:.3g}, residual {:.3g}", info0.rank,
          info0.dim_psi, info0.fallback ? " (min-norm fallback)" : "", info0.pivot_ratio,
          info0.residual);
  ctx.log("mu_E ({}): |mu_E| = {:.4f}; |mu_E - mu_0| = {:.4f}", enum_name(config.expert_mu),
          mu_expert.norm(), (mu_expert - mu0).norm());

  // μ-model → max-margin → solver → policy; φ is computed chunk by chunk (bases get large).
  std::vector<nlohmann::json> fits{lstd_info_json(info0)};
  auto mu_of = [&](const Policy& p, int i) -> Eigen::VectorXd {
    if (i == 0) return mu0;
    Eigen::VectorXd mu = scale * estimator.estimate(p);
    fits.push_back(lstd_info_json(estimator.last_model().info()));
    return mu;
  };
  problem.contrasts = contrast_stage(
      ctx, [&](const Policy& p) -> Eigen::VectorXd { return scale * estimator.estimate(p); });
  MethodResult r =
      apprenticeship_stage(ctx, pi0, {pi0.policy, pi0.file}, phi, nullptr, nullptr, problem, mu_of);
  r.extra["features"] = phi.name();
  r.extra["lstd_fits"] = fits;
  return r;
}

namespace {
const bool lstd_mu_registered = register_method({
    .name = kLstdMuMethod,
    .summary = "LSTD-μ in the batch apprenticeship loop, hand-made basis, BC π0 (baseline)",
    .check = check_baseline,
    .run = run_lstd_mu,
});
}  // namespace

}  // namespace batchirl
