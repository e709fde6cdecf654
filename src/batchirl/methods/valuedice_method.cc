#include "batchirl/methods/valuedice_method.h"

#include "batchirl/il/valuedice.h"
#include "batchirl/methods/stages.h"

namespace batchirl {
namespace fs = std::filesystem;

MethodResult run_valuedice(const MethodContext& ctx) {
  const auto s = settings_from_json<il::ValueDiceSettings>(ctx.own_table(), "valuedice");
  const fs::path policy_file = ctx.out_dir / kValueDiceFile,
                 nu_file = ctx.out_dir / kValueDiceNuFile;
  il::ValueDiceModel model;
  if (ctx.resume && fs::exists(policy_file) && fs::exists(nu_file)) {
    model = il::load_valuedice(policy_file, nu_file);
    ctx.log("valuedice: reusing {} and {} ({} steps)", kValueDiceFile, kValueDiceNuFile,
            model.history.steps_run);
  } else {
    ctx.log(
        "valuedice: {} train transitions ({} episodes), {} steps of batch {}, alpha {}, gamma {}",
        ctx.split.train.num_transitions(), ctx.split.train.num_episodes(), s.steps, s.batch_size,
        s.alpha, s.gamma);
    auto progress = [&](const il::QTrainingHistory& h) {
      ctx.log("valuedice: step {}/{}: train J {:.4f}, validation J {:.4f}, top-1 {:.3f}, {:.1f}s",
              h.steps.back(), s.steps, h.train_loss.back(), h.val_loss.back(), h.val_top1.back(),
              ctx.elapsed_seconds());
    };
    model = il::train_valuedice(ctx.split, s, ctx.config.seed, progress, q_online_selection(ctx));
    il::save_valuedice(policy_file, nu_file, model);
  }
  MethodResult result;
  result.final_policy = model.greedy_policy();
  result.final_policy_record = {{"kind", "file"}, {"path", kValueDiceFile}};
  const il::QTrainingHistory& h = model.history;
  result.extra["valuedice"] = {
      {"steps", h.steps_run},
      {"nu_file", kValueDiceNuFile},
      {"validation_objective", h.val_loss.back()},
      {"validation_top1", h.val_top1.back()},
      {"history", {{"steps", h.steps}, {"val_objective", h.val_loss}, {"val_top1", h.val_top1}}}};
  ctx.log("valuedice: validation J {:.4f}, top-1 {:.3f}, {:.1f}s", h.val_loss.back(),
          h.val_top1.back(), ctx.elapsed_seconds());
  record_online_selection(ctx, model.history, result);
  return result;
}

namespace {
const bool valuedice_registered = register_method({
    .name = kValueDiceMethod,
    .summary = "offline ValueDICE: policy and ν at the saddle point of the DV form of −KL",
    .online_selection = true,
    .settings = method_settings<il::ValueDiceSettings>("valuedice"),
    .run = run_valuedice,
});
}  // namespace

}  // namespace batchirl
