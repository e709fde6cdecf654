#include "batchirl/methods/rcal_method.h"

#include "batchirl/il/rcal.h"
#include "batchirl/methods/stages.h"

namespace batchirl {
namespace fs = std::filesystem;

MethodResult run_rcal(const MethodContext& ctx) {
  const auto s = settings_from_json<il::RcalSettings>(ctx.own_table(), "rcal");
  const fs::path file = ctx.out_dir / kRcalFile;
  il::RcalModel model;
  if (ctx.resume && fs::exists(file)) {
    model = il::load_rcal(file);
    ctx.log("rcal: reusing {} ({} steps)", kRcalFile, model.history.steps_run);
  } else {
    ctx.log(
        "rcal: {} train transitions ({} episodes), {} steps of batch {}, margin {}, lambda {}, "
        "gamma {}",
        ctx.split.train.num_transitions(), ctx.split.train.num_episodes(), s.steps, s.batch_size,
        s.margin, s.lambda, s.gamma);
    auto progress = [&](const il::QTrainingHistory& h) {
      ctx.log("rcal: step {}/{}: train loss {:.4f}, validation loss {:.4f}, top-1 {:.3f}, {:.1f}s",
              h.steps.back(), s.steps, h.train_loss.back(), h.val_loss.back(), h.val_top1.back(),
              ctx.elapsed_seconds());
    };
    model = il::train_rcal(ctx.split, s, ctx.config.seed, progress, q_online_selection(ctx));
    il::save_rcal(file, model);
  }

  const Dataset& val = ctx.split.validation;
  const RewardRanking ranking =
      reward_ranking(val, model.q_values(val.observations), model.rewards(val));
  MethodResult r;
  r.final_policy = model.greedy_policy();
  r.final_policy_record = {{"kind", "file"}, {"path", kRcalFile}};
  const il::QTrainingHistory& h = model.history;
  r.extra["rcal"] = {
      {"steps", h.steps_run},
      {"validation_loss", h.val_loss.back()},
      {"validation_top1", h.val_top1.back()},
      {"validation_reward_expert_action", ranking.expert_action},
      {"validation_reward_other_actions", ranking.other_actions},
      {"history", {{"steps", h.steps}, {"val_loss", h.val_loss}, {"val_top1", h.val_top1}}}};
  ctx.log(
      "rcal: validation loss {:.4f}, top-1 {:.3f}; recovered reward {:.3f} (expert's action) vs "
      "{:.3f} (others), {:.1f}s",
      h.val_loss.back(), h.val_top1.back(), ranking.expert_action, ranking.other_actions,
      ctx.elapsed_seconds());
  record_online_selection(ctx, model.history, r);
  return r;
}

namespace {
const bool rcal_registered = register_method({
    .name = kRcalMethod,
    .summary = "RCAL: large-margin Q classification with an L1 reward (Bellman) regulariser",
    .online_selection = true,
    .settings = method_settings<il::RcalSettings>("rcal"),
    .run = run_rcal,
});
}  // namespace

}  // namespace batchirl
