#include "batchirl/methods/tril_dsfn_method.h"

#include "batchirl/irl/dsfn.h"
#include "batchirl/irl/feature_expectations.h"
#include "batchirl/methods/stages.h"

namespace batchirl {

MethodResult run_tril_dsfn(const MethodContext& ctx) {
  const IrlConfig& config = ctx.config;
  // dataset → TRIL: π0 and φ.
  const Pi0 pi0 = pi0_stage(ctx, /*bc=*/false);
  const il::TrilFeatures phi(pi0.model, config.features);
  // φ of every transition of both splits, computed once: the solver's reward is wᵀφ.
  RowMatrixD phi_train, phi_val;
  phi.features(ctx.split.train.observations, ctx.split.train.actions, phi_train);
  phi.features(ctx.split.validation.observations, ctx.split.validation.actions, phi_val);

  // φ → μ-model (DSFN). Feature expectations enter max-margin as (1−γ)·μ: with φ ∈ [0,1]^d that
  // lies in [0,1]^d too, so the thesis's margin 0.1 ("φ, w normalised, bounded") keeps its
  // meaning.
  // DSFN's seeds derive from the run's seed too (trials of a grid must not share DSFN's
  // initialisation and batches); iteration i adds its own offset.
  auto dsfn_seed = [&](int i) {
    return config.dsfn.seed + 2654435761ULL * config.seed + 1000003ULL * static_cast<uint64_t>(i);
  };
  irl::DsfnSettings dsfn = config.dsfn;
  dsfn.quiet = config.quiet;
  dsfn.seed = dsfn_seed(0);
  irl::DsfnEstimator estimator(ctx.split.train, ctx.split.validation, phi, dsfn);
  const double scale = 1.0 - dsfn.gamma;
  // μ^{π0} first: the bootstrapped μ_E needs a μ-model of a near-expert policy.
  const Eigen::VectorXd mu0 = scale * estimator.estimate(*pi0.policy);
  const Eigen::VectorXd mu_expert =
      scale * irl::expert_feature_expectations(ctx.data, phi, {dsfn.gamma, config.expert_mu},
                                               &estimator.last_model(), pi0.policy.get());
  ctx.log("mu_E ({}): |mu_E| = {:.4f}; |mu_E - mu_0| = {:.4f}", enum_name(config.expert_mu),
          mu_expert.norm(), (mu_expert - mu0).norm());

  // μ-model → max-margin → solver → policy, up to al.max_iterations times.
  auto mu_of = [&](const Policy& p, int i) -> Eigen::VectorXd {
    if (i == 0) return mu0;
    estimator.set_seed(dsfn_seed(i));
    return scale * estimator.estimate(p);
  };
  return apprenticeship_stage(ctx, pi0, phi, &phi_train, &phi_val, mu_expert, mu_of);
}

namespace {
const bool registered = register_method({
    .name = kTrilDsfnMethod,
    .summary = "TRIL (π0, φ) → DSFN μ^π → max-margin w → offline Double DQN, repeated (thesis)",
    .run = run_tril_dsfn,
});
}  // namespace

}  // namespace batchirl
