#include "batchirl/methods/tril_dsfn_method.h"

#include <optional>

#include "batchirl/il/model_rollout.h"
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
  // μ^{π0} first: the bootstrapped μ_E needs a μ-model of a near-expert policy (TRIL's π0,
  // whatever the loop starts from). Each expert episode's row is kept for the noise rule's
  // bootstrap.
  const Eigen::VectorXd mu_tril = scale * estimator.estimate(*pi0.policy);
  BatchAlProblem problem;
  problem.expert_episodes =
      scale * irl::episode_feature_sums(ctx.data, phi, {dsfn.gamma, config.expert_mu},
                                        &estimator.last_model(), pi0.policy.get());
  problem.mu_expert = problem.expert_episodes.colwise().mean().transpose();
  ctx.log("mu_E ({}): |mu_E| = {:.4f}; |mu_E - mu_tril| = {:.4f}", enum_name(config.expert_mu),
          problem.mu_expert.norm(), (problem.mu_expert - mu_tril).norm());
  // Contrasts (the uniform policy), estimated off-policy by the same μ-model with their own seed.
  // Or imagined in TRIL's transition model, from the train split's episode starts.
  auto imagine = [&](const Policy& p) -> Eigen::VectorXd {
    const Dataset& train = ctx.split.train;
    RowMatrixF starts(train.num_episodes(), train.obs_dim());
    for (int e = 0; e < train.num_episodes(); ++e)
      starts.row(e) = train.observations.row(train.episode_begin(e));
    il::ModelRolloutSettings m;
    m.gamma = dsfn.gamma;
    m.rollouts = config.al.model_rollouts;
    m.halt_distance = config.al.model_halt_distance;
    m.seed = dsfn_seed(0) ^ 0x51ed2701a3c2f0b9ULL;
    const il::ModelRolloutResult r =
        il::model_feature_expectations(pi0.model, phi, p, starts, train.observations, m);
    ctx.log("contrast {} imagined in TRIL's model: {} rollouts, mean length {:.1f}, halted {:.2f}",
            p.name(), m.rollouts, r.mean_length, r.halted_share);
    return scale * r.mu;
  };
  problem.contrasts = contrast_stage(
      ctx,
      [&](const Policy& p) -> Eigen::VectorXd {
        estimator.set_seed(dsfn_seed(0) ^ 0x9e3779b97f4a7c15ULL);
        return scale * estimator.estimate(p);
      },
      imagine);

  // The loop's start: TRIL's π0 (the thesis), or BC / uniform for ablations.
  LoopStart start{pi0.policy, pi0.file};
  std::optional<Pi0> bc;
  if (config.pi0 == "bc") {
    bc = pi0_stage(ctx, /*bc=*/true, "bc.h5");
    start = {bc->policy, bc->file};
  } else if (config.pi0 == "uniform") {
    start = {std::make_shared<RandomPolicy>(ctx.data.obs_dim(), ctx.data.num_actions), ""};
  }

  // μ-model → max-margin → solver → policy, up to al.max_iterations times.
  auto mu_of = [&](const Policy& p, int i) -> Eigen::VectorXd {
    if (i == 0 && config.pi0 == "tril") return mu_tril;
    estimator.set_seed(dsfn_seed(i));
    return scale * estimator.estimate(p);
  };
  MethodResult r = apprenticeship_stage(ctx, pi0, start, phi, &phi_train, &phi_val, problem, mu_of);
  r.extra["pi0"] = config.pi0;
  // How TRIL (π0 and φ) and, when the loop starts from it, BC trained: as the tril and bc methods
  // record it (an untrained network here would be a fallback too).
  record_pi0_training(pi0, "tril", r.extra);
  if (bc) {
    const il::TrilHistory& h = bc->model.history;
    r.extra["bc"] =
        training_record(h.iterations_run, h.best_iteration, h.best_val_loss, "val_loss");
  }
  return r;
}

namespace {
const bool tril_dsfn_registered = register_method({
    .name = kTrilDsfnMethod,
    .summary = "TRIL (π0, φ) → DSFN μ^π → max-margin w → offline Double DQN, repeated (thesis)",
    .run = run_tril_dsfn,
});
}  // namespace

}  // namespace batchirl
