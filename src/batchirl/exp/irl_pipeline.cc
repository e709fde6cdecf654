#include "batchirl/exp/irl_pipeline.h"

#include <fmt/format.h>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/split.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The settings as the run uses them: every stage's seed derives from the run's seed, so one
// number reproduces the run; the method may adjust its own (bc records λ = 0).
IrlConfig settings_as_run(const IrlConfig& config, const MethodSpec& method) {
  IrlConfig c = config;
  c.tril.seed = config.seed;
  c.tril.train_fraction = config.train_fraction;
  c.tril.quiet = config.quiet;
  if (method.configure) method.configure(c);
  il::validate(c.tril);
  rl::validate(c.dqn);
  return c;
}

}  // namespace

IrlRunSummary run_irl(const Dataset& data, const std::string& data_path, const IrlConfig& config,
                      const fs::path& out_dir, bool resume) {
  const auto t0 = std::chrono::steady_clock::now();
  const MethodSpec& method = find_method(config.method);
  require(data.num_transitions() > 0, "{}: the dataset is empty", data_path);
  require(!method.discrete_only || data.action_kind == ActionKind::kDiscrete,
          "{}: method {} needs discrete actions, the dataset has continuous ones", data_path,
          method.name);
  // One action leaves nothing to imitate, and top-1 could not tell policies apart.
  require(data.action_kind != ActionKind::kDiscrete || data.num_actions >= 2,
          "{}: the dataset has {} discrete action(s); imitation needs at least 2", data_path,
          data.num_actions);
  require(config.tril.lambda >= 0, "tril.lambda: must be >= 0, got {}", config.tril.lambda);
  // Errors that need only the data (e.g. an unknown env id for a basis) come before any training.
  if (method.check) method.check(config, data, data_path);

  const IrlConfig as_run = settings_as_run(config, method);
  if (resume && fs::exists(out_dir / "config.toml")) {
    IrlConfig before = load_irl_config(out_dir / "config.toml");
    before.quiet = as_run.quiet;  // progress output may differ between the runs
    require(to_json_value(before) == to_json_value(as_run),
            "{}: resume: the configuration differs from the one recorded there",
            (out_dir / "config.toml").string());
  }
  fs::create_directories(out_dir / "policies");
  RunLog log(out_dir / "log.txt", config.quiet);
  write_text_atomically(out_dir / "config.toml",
                        fmt::format("# batchirl irl: configuration as run\n# data = {}\n{}",
                                    data_path, json_to_toml(to_json_value(as_run))));
  log("batchirl irl: method {} on {} ({} episodes, {} transitions), seed {}", method.name,
      data_path, data.num_episodes(), data.num_transitions(), config.seed);

  const Split split = split_episodes(data, {config.train_fraction, config.seed});
  log("split: {} train / {} validation episodes{}", split.train.num_episodes(),
      split.validation.num_episodes(), split.overlapping ? " (one episode: overlapping)" : "");

  const MethodContext ctx{data, data_path, split, as_run, out_dir, log, resume, t0};
  const MethodResult r = method.run(ctx);
  require(r.final_policy != nullptr && r.final_policy_record.is_object(),
          "method {}: returned no final policy", method.name);

  json result = r.extra;
  result["method"] = method.name;
  result["env_id"] = data.env_id;
  result["data"] = data_path;
  result["seed"] = config.seed;
  result["validation_episodes"] = split.validation_episodes;
  result["final_policy"] = r.final_policy_record;

  IrlRunSummary summary;
  summary.method = method.name;
  summary.stop_reason = r.stop_reason;
  summary.chosen = r.chosen;
  summary.iterations = r.iterations;
  summary.validation_top1 = top1_accuracy(*r.final_policy, split.validation);
  summary.validation_top3 = top_k_match(*r.final_policy, split.validation, 3);
  summary.seconds = ctx.elapsed_seconds();
  result["stop_reason"] = summary.stop_reason;
  result["validation_top1"] = summary.validation_top1;
  result["validation_top3"] =
      summary.validation_top3 ? json(*summary.validation_top3) : json(nullptr);
  result["seconds"] = summary.seconds;
  // result.json last: its presence marks a finished run.
  write_text_atomically(out_dir / "result.json", result.dump(2));
  log("done in {:.1f}s: final policy top-1 {:.4f}, top-3 {} on validation", summary.seconds,
      summary.validation_top1,
      summary.validation_top3 ? fmt::format("{:.4f}", *summary.validation_top3) : "n/a");
  return summary;
}

}  // namespace batchirl
