#include "batchirl/exp/irl_pipeline.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <optional>
#include <vector>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/dir_lock.h"
#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/split.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/rl/rollout.h"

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
  // Every setting of every stage is checked here, before anything is written: a value only a
  // late stage would refuse (a DSFN width, an [al] count) must not cost a finished run directory
  // its config.toml, log.txt or tril.h5. Reading the settings back runs each table's validate.
  irl_config_from_json(to_json_value(c), "settings");
  return c;
}

// Where a run writes: out_dir itself, or (replace = true and out_dir holds anything but its lock)
// a hidden sibling ".<name>.partial.<pid>" that commit() swaps in for out_dir. Destroyed without
// commit(), it removes the sibling and leaves out_dir as it was.
class StagedDir {
 public:
  StagedDir(const fs::path& out_dir, bool replace)
      : target_(fs::absolute(out_dir).lexically_normal()) {
    if (!target_.has_filename()) target_ = target_.parent_path();
    bool occupied = false;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out_dir, ec))
      if (e.path().filename() != DirLock::kFileName) occupied = true;
    if (!replace || !occupied) {
      dir_ = target_ = out_dir;  // in place, the path as given
      return;
    }
    const std::string name = target_.filename().string();
    const long pid = static_cast<long>(::getpid());
    dir_ = target_.parent_path() / fmt::format(".{}.partial.{}", name, pid);
    old_ = target_.parent_path() / fmt::format(".{}.old.{}", name, pid);
    fs::remove_all(dir_);
    fs::remove_all(old_);
  }
  ~StagedDir() {
    if (staged() && !committed_) {
      std::error_code ec;
      fs::remove_all(dir_, ec);
    }
  }
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;

  const fs::path& dir() const { return dir_; }

  // Two renames: the old run aside, the new one in its place; then the old one is removed.
  void commit() const {
    if (!staged()) return;
    std::error_code ec;
    fs::rename(target_, old_, ec);
    require(!ec, "{}: cannot move the previous run aside: {}", target_.string(), ec.message());
    fs::rename(dir_, target_, ec);
    if (ec) {
      std::error_code back;
      fs::rename(old_, target_, back);
      fail("{}: cannot move the new run into place: {}", target_.string(), ec.message());
    }
    committed_ = true;
    fs::remove_all(old_, ec);
  }

 private:
  bool staged() const { return dir_ != target_; }

  fs::path target_, dir_, old_;
  mutable bool committed_ = false;
};

}  // namespace

IrlConfig irl_settings_as_run(const IrlConfig& config) {
  return settings_as_run(config, find_method(config.method));
}

IrlRunSummary run_irl(const Dataset& data, const std::string& data_path, const IrlConfig& config,
                      const fs::path& out_dir, bool resume) {
  const auto t0 = std::chrono::steady_clock::now();
  const MethodSpec& method = find_method(config.method);
  require(data.num_transitions() > 0, "{}: the dataset is empty", data_path);
  require(!method.discrete_only || data.action_kind == ActionKind::kDiscrete,
          "{}: method {} needs discrete actions, the dataset has continuous ones", data_path,
          method.name);
  require(!method.needs_next_observations || data.has_next_observations(),
          "{}: method {} needs next observations (s'), the dataset has none (an (s, a)-only "
          "dataset; {} run on one)",
          data_path, method.name, methods_without_next_observations_text());
  // One action leaves nothing to imitate, and top-1 could not tell policies apart.
  require(data.action_kind != ActionKind::kDiscrete || data.num_actions >= 2,
          "{}: the dataset has {} discrete action(s); imitation needs at least 2", data_path,
          data.num_actions);
  require(config.tril.lambda >= 0, "tril.lambda: must be >= 0, got {}", config.tril.lambda);
  // The split comes before any file is written, so a test set the data cannot hold fails at once.
  Split split = split_episodes(data, {config.train_fraction, config.seed, config.test_fraction});
  // The test episodes leave the split before the method runs: its context holds train and
  // validation only, and its dataset is their union (in source order), so nothing a method can
  // reach (μ_E, early stopping, policy selection) depends on the test episodes.
  const Dataset test = std::move(split.test);
  const std::vector<int> test_episodes = std::move(split.test_episodes);
  split.test = data.empty_like();
  split.test_episodes.clear();
  std::optional<Dataset> seen;
  if (!test_episodes.empty()) {
    std::vector<int> ids = split.train_episodes;
    ids.insert(ids.end(), split.validation_episodes.begin(), split.validation_episodes.end());
    std::sort(ids.begin(), ids.end());
    seen = data.subset(ids);
  }
  const Dataset& method_data = seen ? *seen : data;

  // Errors that need only the data (e.g. an unknown env id for a basis) come before any training.
  if (method.check) method.check(config, method_data, data_path);

  const IrlConfig as_run = settings_as_run(config, method);
  // Online selection (not batch; off by default) is the one place a run reaches the simulator.
  std::unique_ptr<Env> selection_env;
  OnlineScorer online;
  if (as_run.online_selection.every > 0) {
    require(method.online_selection,
            "online_selection.every: method {} does not select online ({} do)", method.name,
            methods_with_online_selection_text());
    const std::vector<std::string> ids = env_ids();
    require(std::find(ids.begin(), ids.end(), data.env_id) != ids.end(),
            "{}: online_selection needs the simulator of the dataset's env, and '{}' is not an "
            "environment batchirl has",
            data_path, data.env_id);
    selection_env = make_env(data.env_id);
    online = [env = selection_env.get(), start = as_run.online_selection.start_seed,
              end = as_run.online_selection.end_seed,
              calls = uint64_t{0}](const Policy& policy, int episodes) mutable {
      RolloutSettings rs;
      rs.episodes = episodes;
      rs.seed = start + calls * static_cast<uint64_t>(episodes);
      require(end == 0 || rs.seed + static_cast<uint64_t>(episodes) <= end,
              "online_selection: evaluation {} would start episodes at reset({}) to reset({}), "
              "past end_seed = {}: raise every or lower episodes",
              calls + 1, rs.seed, rs.seed + static_cast<uint64_t>(episodes) - 1, end);
      ++calls;
      const ReturnStats r = rollout_returns(*env, policy, rs);
      int64_t steps = 0;
      for (int len : r.lengths) steps += len;
      return OnlineScore{r.mean, steps};
    };
  }
  // One process per run directory (core/dir_lock.h); held until the run returns.
  const DirLock lock(out_dir, "irl --out");
  if (resume && fs::exists(out_dir / "config.toml")) {
    IrlConfig before = load_irl_config(out_dir / "config.toml");
    before.quiet = as_run.quiet;  // progress output may differ between the runs
    require(to_json_value(before) == to_json_value(as_run),
            "{}: resume: the configuration differs from the one recorded there",
            (out_dir / "config.toml").string());
  }
  // A fresh run over a directory that already holds one is written beside it and swapped in at
  // the end, so the old run stays whole until the new one is (and stays whole if it fails). A
  // fresh run into an empty directory, and --resume, work in place.
  const StagedDir staged(out_dir, !resume);
  const fs::path& dir = staged.dir();
  fs::create_directories(dir / "policies");
  RunLog log(dir / "log.txt", config.quiet);
  write_text_atomically(dir / "config.toml",
                        fmt::format("# batchirl irl: configuration as run\n# data = {}\n{}",
                                    data_path, json_to_toml(to_json_value(as_run))));
  log("batchirl irl: method {} on {} ({} episodes, {} transitions{}), seed {}", method.name,
      data_path, data.num_episodes(), data.num_transitions(),
      data.has_next_observations() ? "" : ", (s, a) only", config.seed);
  log("split: {} train / {} validation / {} test episodes{}", split.train.num_episodes(),
      split.validation.num_episodes(), test_episodes.size(),
      split.overlapping ? " (one episode: train and validation overlap)" : "");

  const MethodContext ctx{
      method_data, data_path, split,
      as_run,      dir,       log,
      resume,      t0,        as_run.online_selection.every > 0 ? &online : nullptr};
  if (ctx.online)
    log("online selection (NOT batch): every {} steps, {} episodes of {} from reset({}) on",
        as_run.online_selection.every, as_run.online_selection.episodes, data.env_id,
        as_run.online_selection.start_seed);
  const MethodResult r = method.run(ctx);
  require(r.final_policy != nullptr && r.final_policy_record.is_object(),
          "method {}: returned no final policy", method.name);

  json result = r.extra;
  result["method"] = method.name;
  result["env_id"] = data.env_id;
  result["data"] = data_path;
  // The file's first data_episodes episodes were the run's data (a grid cell takes the first n of
  // a longer recording); the split's ids below index them.
  result["data_episodes"] = data.num_episodes();
  result["seed"] = config.seed;
  result["train_episodes"] = split.train_episodes;
  result["validation_episodes"] = split.validation_episodes;
  result["test_episodes"] = test_episodes;
  result["final_policy"] = r.final_policy_record;

  auto value = [](const std::optional<double>& x) { return x ? json(*x) : json(nullptr); };
  IrlRunSummary summary;
  summary.method = method.name;
  summary.stop_reason = r.stop_reason;
  summary.chosen = r.chosen;
  summary.iterations = r.iterations;
  // Measured once, after the method has returned its policy; test only with test episodes.
  if (data.action_kind == ActionKind::kDiscrete) {
    summary.validation_top1 = top1_accuracy(*r.final_policy, split.validation);
    summary.validation_top3 = top_k_match(*r.final_policy, split.validation, 3);
    if (test.num_episodes() > 0) {
      summary.test_top1 = top_k_match(*r.final_policy, test, 1);
      summary.test_top3 = top_k_match(*r.final_policy, test, 3);
    }
  } else {
    summary.validation_action_mse = greedy_action_mse(*r.final_policy, split.validation);
    if (test.num_episodes() > 0) summary.test_action_mse = greedy_action_mse(*r.final_policy, test);
  }
  summary.seconds = ctx.elapsed_seconds();
  result["stop_reason"] = summary.stop_reason;
  result["validation_top1"] = value(summary.validation_top1);
  result["validation_top3"] = value(summary.validation_top3);
  result["test_top1"] = value(summary.test_top1);
  result["test_top3"] = value(summary.test_top3);
  if (data.action_kind == ActionKind::kContinuous) {  // discrete runs' files stay as they were
    result["validation_action_mse"] = value(summary.validation_action_mse);
    result["test_action_mse"] = value(summary.test_action_mse);
  }
  result["seconds"] = summary.seconds;
  // result.json last: its presence marks a finished run.
  write_text_atomically(dir / "result.json", result.dump(2));
  auto shown = [](const std::optional<double>& x) {
    return x ? fmt::format("{:.4f}", *x) : std::string("n/a");
  };
  if (data.action_kind == ActionKind::kDiscrete) {
    log("done in {:.1f}s: final policy validation top-1 {}, top-3 {}; test top-1 {}, top-3 {}",
        summary.seconds, shown(summary.validation_top1), shown(summary.validation_top3),
        shown(summary.test_top1), shown(summary.test_top3));
  } else {
    auto shown_mse = [](const std::optional<double>& x) {
      return x ? fmt::format("{:.4g}", *x) : std::string("n/a");
    };
    log("done in {:.1f}s: final policy validation action mse {}; test action mse {}",
        summary.seconds, shown_mse(summary.validation_action_mse),
        shown_mse(summary.test_action_mse));
  }
  staged.commit();
  return summary;
}

}  // namespace batchirl
