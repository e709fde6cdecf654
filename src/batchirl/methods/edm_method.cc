#include "batchirl/methods/edm_method.h"

#include "batchirl/il/edm.h"
#include "batchirl/methods/stages.h"

namespace batchirl {
namespace fs = std::filesystem;

MethodResult run_edm(const MethodContext& ctx) {
  const auto s = settings_from_json<il::EdmSettings>(ctx.own_table(), "edm");
  const fs::path file = ctx.out_dir / kEdmFile;
  il::EdmModel model;
  if (ctx.resume && fs::exists(file)) {
    model = il::load_edm(file);
    ctx.log("edm: reusing {} ({} steps)", kEdmFile, model.history.steps_run);
  } else {
    ctx.log(
        "edm: {} train states ({} episodes), {} steps of batch {}, occupancy weight {}, SGLD {} "
        "steps of {} (noise {})",
        ctx.split.train.num_transitions(), ctx.split.train.num_episodes(), s.steps, s.batch_size,
        s.occupancy_weight, s.sgld_steps, s.sgld_step, s.sgld_noise);
    auto progress = [&](const il::QTrainingHistory& h) {
      ctx.log(
          "edm: step {}/{}: train loss {:.4f}, validation cross-entropy {:.4f}, top-1 {:.3f}, "
          "{:.1f}s",
          h.steps.back(), s.steps, h.train_loss.back(), h.val_loss.back(), h.val_top1.back(),
          ctx.elapsed_seconds());
    };
    model = il::train_edm(ctx.split, s, ctx.config.seed, progress, q_online_selection(ctx));
    il::save_edm(file, model);
  }
  MethodResult r;
  r.final_policy = model.greedy_policy();
  r.final_policy_record = {{"kind", "file"}, {"path", kEdmFile}};
  const il::QTrainingHistory& h = model.history;
  r.extra["edm"] = {
      {"steps", h.steps_run},
      {"validation_cross_entropy", h.val_loss.back()},
      {"validation_top1", h.val_top1.back()},
      {"history",
       {{"steps", h.steps}, {"val_cross_entropy", h.val_loss}, {"val_top1", h.val_top1}}}};
  ctx.log("edm: validation cross-entropy {:.4f}, top-1 {:.3f}, {:.1f}s", h.val_loss.back(),
          h.val_top1.back(), ctx.elapsed_seconds());
  record_online_selection(ctx, model.history, r);
  return r;
}

namespace {
const bool edm_registered = register_method({
    .name = kEdmMethod,
    .summary = "EDM: a classifier that is also an energy-based model of the expert's occupancy",
    .needs_next_observations = false,  // EDM's protocol keeps (s, a) only
    .online_selection = true,
    .settings = method_settings<il::EdmSettings>("edm"),
    .run = run_edm,
});
}  // namespace

}  // namespace batchirl
