#include "batchirl/methods/avril_method.h"

#include "batchirl/il/avril.h"
#include "batchirl/methods/stages.h"

namespace batchirl {
namespace fs = std::filesystem;

MethodResult run_avril(const MethodContext& ctx) {
  const auto s = settings_from_json<il::AvrilSettings>(ctx.own_table(), "avril");
  const fs::path q_file = ctx.out_dir / kAvrilFile, reward_file = ctx.out_dir / kAvrilRewardFile;
  il::AvrilModel model;
  if (ctx.resume && fs::exists(q_file) && fs::exists(reward_file)) {
    model = il::load_avril(q_file, reward_file);
    ctx.log("avril: reusing {} and {} ({} steps)", kAvrilFile, kAvrilRewardFile,
            model.history.steps_run);
  } else {
    ctx.log(
        "avril: {} train transitions ({} episodes), {} steps of batch {}, lambda {}, gamma {}, "
        "{} reward",
        ctx.split.train.num_transitions(), ctx.split.train.num_episodes(), s.steps, s.batch_size,
        s.lambda, s.gamma, s.state_only ? "state-only" : "state-action");
    auto progress = [&](const il::QTrainingHistory& h) {
      ctx.log("avril: step {}/{}: train loss {:.4f}, validation loss {:.4f}, top-1 {:.3f}, {:.1f}s",
              h.steps.back(), s.steps, h.train_loss.back(), h.val_loss.back(), h.val_top1.back(),
              ctx.elapsed_seconds());
    };
    model = il::train_avril(ctx.split, s, ctx.config.seed, progress, q_online_selection(ctx));
    il::save_avril(q_file, reward_file, model);
  }

  // The posterior mean reward on the validation split's expert (s, a).
  const Dataset& val = ctx.split.validation;
  const std::vector<double> r = model.reward_means(val.observations, val.actions);
  double mean_reward = 0;
  for (double v : r) mean_reward += v / static_cast<double>(r.size());
  MethodResult result;
  result.final_policy = model.greedy_policy();
  result.final_policy_record = {{"kind", "file"}, {"path", kAvrilFile}};
  const il::QTrainingHistory& h = model.history;
  result.extra["avril"] = {
      {"steps", h.steps_run},
      {"reward_file", kAvrilRewardFile},
      {"validation_loss", h.val_loss.back()},
      {"validation_top1", h.val_top1.back()},
      {"validation_reward_mean", mean_reward},
      {"history", {{"steps", h.steps}, {"val_loss", h.val_loss}, {"val_top1", h.val_top1}}}};
  ctx.log(
      "avril: validation loss {:.4f}, top-1 {:.3f}; posterior mean reward {:.3f} on the "
      "expert's (s, a), {:.1f}s",
      h.val_loss.back(), h.val_top1.back(), mean_reward, ctx.elapsed_seconds());
  record_online_selection(ctx, model.history, result);
  return result;
}

namespace {
const bool avril_registered = register_method({
    .name = kAvrilMethod,
    .summary = "AVRIL: variational reward posterior + Q-network policy by the ELBO",
    .online_selection = true,
    .settings = method_settings<il::AvrilSettings>("avril"),
    .run = run_avril,
});
}  // namespace

}  // namespace batchirl
