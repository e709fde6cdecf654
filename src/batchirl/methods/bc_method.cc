#include "batchirl/methods/bc_method.h"

#include "batchirl/il/continuous_bc.h"
#include "batchirl/methods/stages.h"

namespace batchirl {

namespace {

// Box actions: the squared-error regression of il/continuous_bc.h, saved as bc.h5.
MethodResult run_continuous_bc(const MethodContext& ctx) {
  require(ctx.online == nullptr,
          "online_selection: bc selects online for discrete actions only (its greedy policy is the "
          "action head's argmax)");
  const std::string file = "bc.h5";
  const bool reuse = ctx.resume && std::filesystem::exists(ctx.out_dir / file);
  Split storage;
  const il::ContinuousBcModel m =
      reuse ? il::load_continuous_bc(ctx.out_dir / file)
            : il::train_continuous_bc(fit_split(ctx, storage), ctx.config.tril);
  if (!reuse) il::save_continuous_bc(ctx.out_dir / file, m);
  const auto& h = m.history;
  ctx.log("bc (continuous): {} iterations (best at {}{}), validation mse {:.5f}, {:.1f}s",
          h.iterations_run, h.best_iteration, h.best_iteration == 0 ? ": untrained" : "",
          h.best_val_mse, ctx.elapsed_seconds());
  MethodResult r;
  r.final_policy = m.policy();
  r.final_policy_record = {{"kind", "file"}, {"path", file}};
  r.extra["bc"] = training_record(h.iterations_run, h.best_iteration, h.best_val_mse, "val_mse");
  return r;
}

}  // namespace

MethodResult run_bc(const MethodContext& ctx) {
  if (ctx.data.action_kind == ActionKind::kContinuous) return run_continuous_bc(ctx);
  const Pi0 pi0 = pi0_stage(ctx, /*bc=*/true);
  return pi0_result(ctx, pi0, "bc");
}

namespace {
const bool bc_registered = register_method({
    .name = kBcMethod,
    .summary = "behaviour cloning (the TRIL network with λ = 0; squared error for Box actions)",
    .discrete_only = false,
    .needs_next_observations = false,
    .online_selection = true,  // discrete actions, with tril.stopping = "fixed" (il/tril.h)
    // config.toml records the λ that ran.
    .configure =
        [](IrlConfig& c) {
          c.tril.lambda = 0.0;
          check_pi0_online_selection(c);
        },
    .run = run_bc,
});
}  // namespace

}  // namespace batchirl
