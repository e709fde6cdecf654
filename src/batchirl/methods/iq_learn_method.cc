#include "batchirl/methods/iq_learn_method.h"

#include <cmath>

#include "batchirl/il/iq_learn.h"
#include "batchirl/methods/stages.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

MethodResult run_iq_learn(const MethodContext& ctx) {
  const auto s = settings_from_json<il::IqLearnSettings>(ctx.own_table(), "iq_learn");
  const fs::path file = ctx.out_dir / kIqLearnFile;
  const bool reuse = ctx.resume && fs::exists(file);
  il::IqLearnModel model;
  if (reuse) {
    model = il::load_iq_learn(file);
    ctx.log("iq-learn: reusing {} ({} steps)", kIqLearnFile, model.history.steps_run);
  } else {
    ctx.log(
        "iq-learn: {} train transitions ({} episodes), {} steps of batch {}, divergence {}, value "
        "term {}, temperature {}, gamma {}",
        ctx.split.train.num_transitions(), ctx.split.train.num_episodes(), s.steps, s.batch_size,
        enum_name(s.divergence), enum_name(s.value_loss), s.temperature, s.gamma);
    auto progress = [&](const il::IqLearnHistory& h) {
      ctx.log(
          "iq-learn: step {}/{}: train loss {:.4f}, validation loss {:.4f}, top-1 {:.3f}, {:.1f}s",
          h.steps.back(), s.steps, h.train_loss.back(), h.val_loss.back(), h.val_top1.back(),
          ctx.elapsed_seconds());
    };
    model = il::train_iq_learn(ctx.split, s, ctx.config.seed, progress, q_online_selection(ctx));
    il::save_iq_learn(file, model);
  }

  // The recovered reward on the validation split: the expert's action against the others'
  // mean, a check that r ranks what the expert did first (Q − γV(s′) shares V(s′) across a).
  const Dataset& val = ctx.split.validation;
  const RewardRanking ranking =
      reward_ranking(val, model.q_values(val.observations), model.rewards(val));
  const double expert_mean = ranking.expert_action, other_mean = ranking.other_actions;

  MethodResult r;
  r.final_policy = model.greedy_policy();
  r.final_policy_record = {{"kind", "file"}, {"path", kIqLearnFile}};
  const il::IqLearnHistory& h = model.history;
  r.extra["iq_learn"] = {
      {"steps", h.steps_run},
      {"validation_loss", h.val_loss.back()},
      {"validation_top1", h.val_top1.back()},
      {"validation_reward_expert_action", expert_mean},
      {"validation_reward_other_actions", other_mean},
      {"history", {{"steps", h.steps}, {"val_loss", h.val_loss}, {"val_top1", h.val_top1}}}};
  ctx.log(
      "iq-learn: validation loss {:.4f}, top-1 {:.3f}; recovered reward {:.3f} (expert's action) "
      "vs {:.3f} (others), {:.1f}s",
      h.val_loss.back(), h.val_top1.back(), expert_mean, other_mean, ctx.elapsed_seconds());
  record_online_selection(ctx, model.history, r);
  return r;
}

namespace {
const bool iq_learn_registered = register_method({
    .name = kIqLearnMethod,
    .summary = "offline IQ-Learn: soft-Q network by the inverse soft-Q objective (χ²)",
    .online_selection = true,
    .settings = method_settings<il::IqLearnSettings>("iq_learn"),
    .run = run_iq_learn,
});
}  // namespace

}  // namespace batchirl
