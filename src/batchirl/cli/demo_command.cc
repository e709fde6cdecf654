// `batchirl demo`: the README's main job on a built-in default. From the committed CartPole-v0
// expert it records 10 demonstration episodes, then runs behaviour cloning, TRIL, TRIL+DSFN,
// LSTD-μ and SCIRL on them with no simulator access, evaluates every policy in the simulator next
// to the expert and a random policy, and transfers every learned reward (an online DQN trained on
// it alone, scored on the true return) beside the random-w and zero-reward controls, printing one
// table (also written as results.json / .csv).
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "batchirl/cli/commands.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/data/split.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/exp/transfer.h"
#include "batchirl/methods/run_reward.h"
#include "batchirl/rl/expert_preset.h"

namespace batchirl::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct DemoOptions {
  std::string env_id = "CartPole-v0";
  std::string expert;  // default models/experts/<env>/model.h5
  std::string config;  // optional IRL settings (TOML)
  std::string out = "runs/demo";
  int episodes = 10;
  int eval_episodes = 100;
  uint64_t seed = 0;
  bool transfer = true;
  int64_t transfer_steps = 0;  // 0 = the env's expert preset
};

struct Row {
  std::string name;
  EvalResult eval;
  double seconds = 0;
  std::optional<double> transfer;  // normalised true return of the reward's transfer
  std::string note;                // what produced the row when it is not obvious
};

void run_demo(const DemoOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  auto env = make_env(opt.env_id);
  const EnvSpec& spec = env->spec();
  // The batch methods, top-k matching and the DQN transfer are discrete-only: say so before any
  // episode is recorded.
  require(spec.action_space.is_discrete(),
          "demo: {} has Box actions {}; the batch methods need Discrete ones (for Box envs use "
          "batchirl gmmil)",
          spec.id, spec.action_space.describe());
  const fs::path expert_path =
      opt.expert.empty() ? fs::path("models/experts") / spec.id / "model.h5" : fs::path(opt.expert);
  require(fs::exists(expert_path),
          "demo: expert model {} not found (run from the repository root "
          "or pass --expert)",
          expert_path.string());
  auto expert = load_policy_file(expert_path);

  // 1. Demonstrations from the expert (greedy), start states reset(seed + 100 + k).
  RolloutSettings record;
  record.episodes = opt.episodes;
  record.seed = opt.seed + 100;
  Dataset data = collect_episodes(*env, *expert, record);
  const fs::path data_path = fs::path(opt.out) / "demos.h5";
  save_dataset(data_path, data);
  fmt::print("recorded {} expert episodes ({} transitions) -> {}\n", data.num_episodes(),
             data.num_transitions(), data_path.string());

  // 2. Batch learning, no simulator.
  IrlConfig base;
  if (!opt.config.empty()) base = load_irl_config(opt.config);
  base.seed = opt.seed;
  // The pipeline's split (same settings), so the table's validation set is every run's.
  const Split split = split_episodes(data, {base.train_fraction, base.seed, base.test_fraction});
  // 3. Evaluation in the simulator (the batch constraint is relaxed only here): every row on the
  // same start states, top-1/top-3 on the validation episodes (labelled so: early stopping and
  // policy selection have seen them).
  EvalSettings eval;
  eval.heldout_set = "validation";
  eval.episodes = opt.eval_episodes;
  eval.seed = opt.seed + 10000;  // evaluation starts differ from the demonstrations'
  std::vector<Row> rows;
  rows.push_back(
      {"expert", evaluate(*env, *expert, expert.get(), &split.validation, eval), 0, {}, {}});
  const RandomPolicy random(spec.obs_dim, spec.num_actions);
  rows.push_back(
      {"random", evaluate(*env, random, expert.get(), &split.validation, eval), 0, {}, {}});
  // The learned reward's transfer (and the controls'): normalised true return, or none.
  auto transfer = [&](const fs::path& run, const std::string& kind) -> std::optional<double> {
    TransferRunOptions o;
    o.env_id = spec.id;
    o.run_dir = run;
    o.reward = kind;
    o.dqn = rl::expert_preset(spec.id);
    if (opt.transfer_steps > 0) o.dqn.max_steps = opt.transfer_steps;
    o.dqn.quiet = true;
    o.episodes = opt.eval_episodes;
    o.seed = opt.seed + 20000;
    o.expert = expert_path.string();
    const json j = run_transfer(o);
    return j["normalized_return"].is_null() ? std::nullopt
                                            : std::optional(j["normalized_return"].get<double>());
  };
  for (const std::string m : {"bc", "tril", "tril+dsfn", "lstd-mu", "scirl"}) {
    IrlConfig c = base;
    c.method = m;
    c.quiet = true;  // each run's log is in its run directory
    const fs::path run = fs::path(opt.out) / m;
    fmt::print("running {} ...\n", m);
    std::fflush(stdout);
    IrlRunSummary s = run_irl(data, data_path.string(), c, run);
    auto policy = load_run_policy(run);
    Row row{m, evaluate(*env, *policy, expert.get(), &split.validation, eval), s.seconds, {}, {}};
    if (s.iterations == 0 && (m == "tril+dsfn" || m == "lstd-mu")) row.note = "pi0 returned";
    if (opt.transfer && method_learns_reward(m)) {
      fmt::print("  transferring its reward ...\n");
      std::fflush(stdout);
      row.transfer = transfer(run, "learned");
    }
    rows.push_back(row);
  }
  if (opt.transfer) {
    // Controls on TRIL+DSFN's φ: how much of a transfer is the task rather than the reward.
    const fs::path run = fs::path(opt.out) / "tril+dsfn";
    for (const std::string kind : {"random", "zero"}) {
      fmt::print("control: {} reward ...\n", kind);
      std::fflush(stdout);
      Row row{kind == "random" ? "random-w" : "zero-r",
              {},
              0,
              transfer(run, kind),
              kind == "random" ? "control: random unit w, TRIL's φ" : "control: constant reward"};
      rows.push_back(row);
    }
  }

  fmt::print("\n{} — {} demonstration episodes, {} evaluation episodes (seed {})\n", spec.id,
             opt.episodes, opt.eval_episodes, eval.seed);
  fmt::print("{:<10} {:>17} {:>11} {:>9} {:>9} {:>9} {:>8}  {}\n", "method", "return", "normalised",
             "val top-1", "val top-3", "transfer", "time", "note");
  json results = json::array();
  std::string csv =
      "method,mean_return,std_return,normalized_return,validation_top1,validation_top3,"
      "transfer_normalized_return,seconds,note\n";
  // Top-k where k ≥ |A| (or without held-out data) is n/a in the table, null in results.json
  // and an empty field in results.csv.
  auto shown = [](const std::optional<double>& x) {
    return x ? fmt::format("{:.3f}", *x) : std::string("n/a");
  };
  auto json_value = [](const std::optional<double>& x) { return x ? json(*x) : json(nullptr); };
  auto csv_value = [](const std::optional<double>& x) {
    return x ? fmt::format("{}", *x) : std::string();
  };
  for (const Row& r : rows) {
    if (r.name == "random-w" || r.name == "zero-r") {
      // A control row has no policy of its own, only a transfer.
      fmt::print("{:<10} {:>17} {:>11} {:>9} {:>9} {:>9} {:>8}  {}\n", r.name, "", "", "", "",
                 shown(r.transfer), "", r.note);
      results.push_back({{"method", r.name},
                         {"transfer_normalized_return", json_value(r.transfer)},
                         {"note", r.note}});
      csv += fmt::format("{},,,,,,{},,{}\n", r.name, csv_value(r.transfer), r.note);
      continue;
    }
    const ReturnStats& ret = r.eval.policy;
    // The demo's table shows 0 where the expert does not beat random (eval and the grid: null).
    const double norm = r.eval.normalized_return.value_or(0.0);
    const std::optional<double> top1 = r.eval.top(1), top3 = r.eval.top(3);
    fmt::print("{:<10} {:>8.2f} ± {:<6.2f} {:>11.3f} {:>9} {:>9} {:>9} {:>7.1f}s  {}\n", r.name,
               ret.mean, ret.std, norm, shown(top1), shown(top3), shown(r.transfer), r.seconds,
               r.note);
    results.push_back({{"method", r.name},
                       {"mean_return", ret.mean},
                       {"std_return", ret.std},
                       {"normalized_return", norm},
                       {"validation_top1", json_value(top1)},
                       {"validation_top3", json_value(top3)},
                       {"transfer_normalized_return", json_value(r.transfer)},
                       {"seconds", r.seconds},
                       {"note", r.note}});
    csv += fmt::format("{},{},{},{},{},{},{},{},{}\n", r.name, ret.mean, ret.std, norm,
                       csv_value(top1), csv_value(top3), csv_value(r.transfer), r.seconds, r.note);
  }
  write_text_atomically(fs::path(opt.out) / "results.json",
                        json{{"env", spec.id},
                             {"episodes", opt.episodes},
                             {"eval_episodes", opt.eval_episodes},
                             {"seed", opt.seed},
                             {"results", results}}
                            .dump(2));
  write_text_atomically(fs::path(opt.out) / "results.csv", csv);
  fmt::print(
      "val top-1/top-3: action match on the {} validation episodes (seen by early stopping and "
      "policy selection, not by training); transfer: normalised true return of an online DQN "
      "trained in the simulator on the method's learned reward alone (rescaled to mean |r| = 1 on "
      "the batch); results in {} ({:.0f}s)\n",
      split.validation.num_episodes(), opt.out,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* demo = app.add_subcommand(
      "demo",
      "Main job: expert demos -> BC, TRIL, TRIL+DSFN, LSTD-mu, SCIRL (batch) -> simulator "
      "evaluation and reward transfer");
  demo->add_option("--env", opt->env_id, "Gymnasium id")->capture_default_str();
  demo->add_option("--expert", opt->expert, "expert model (default models/experts/ID/model.h5)");
  demo->add_option("--config", opt->config, "IRL settings (TOML)");
  demo->add_option("--out", opt->out, "output directory")->capture_default_str();
  demo->add_option("--episodes", opt->episodes, "demonstration episodes")
      ->capture_default_str()
      ->check(kPositive);
  demo->add_option("--eval-episodes", opt->eval_episodes, "evaluation episodes")
      ->capture_default_str()
      ->check(kPositive);
  demo->add_option("--seed", opt->seed, "seed")->check(kSeedCheck)->capture_default_str();
  demo->add_flag("!--no-transfer", opt->transfer, "skip the reward-transfer column");
  demo->add_option("--transfer-steps", opt->transfer_steps,
                   "online DQN steps per transfer (default: the env's expert preset)")
      ->check(kNonNegative);
  demo->callback([opt] { run_demo(*opt); });
}

}  // namespace batchirl::cli
