// `batchirl irl` (the batch-IRL pipeline from a dataset) and `batchirl eval` (simulator rollouts,
// value error and held-out action matching of a run or a single policy file).
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "batchirl/cli/commands.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/core/settings.h"
#include "batchirl/data/io.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/eval/sepsis.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/gmmil.h"
#include "batchirl/methods/run_settings.h"

namespace batchirl::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct IrlOptions {
  std::string data, method, out, config;
  std::string task;  // mimic-sepsis cohorts only: vaso5 (default) | full25
  bool keep_dose_features = false;
  std::optional<uint64_t> seed;
  bool quiet = false;
  bool resume = false;
};

void run_irl_command(const IrlOptions& opt) {
  IrlConfig config;
  if (!opt.config.empty()) config = load_irl_config(opt.config);
  if (!opt.method.empty()) {
    find_method(opt.method);  // Error listing the registered methods
    config.method = opt.method;
  }
  if (opt.seed) config.seed = *opt.seed;
  config.quiet = config.quiet || opt.quiet;
  DatasetReadOptions read;
  if (!opt.task.empty() || opt.keep_dose_features) {
    // The mapping of a mimic_sepsis cohort; result.json's env_id records the task
    // (mimic-sepsis-vaso5 / -full25).
    require(detect_format_for_reading(opt.data) == DatasetFormat::kMimicSepsis,
            "{}: --task and --keep-dose-features apply to mimic-sepsis cohorts, this is {}",
            opt.data, format_name(detect_format_for_reading(opt.data)));
    if (!opt.task.empty()) read.mimic_sepsis.task = parse_enum<MimicSepsisTask>(opt.task, "--task");
    read.mimic_sepsis.keep_dose_features = opt.keep_dose_features;
  }
  Dataset data = load_dataset(opt.data, read);
  IrlRunSummary s = run_irl(data, opt.data, config, opt.out, opt.resume);
  auto shown = [](const std::optional<double>& x) {
    return x ? fmt::format("{:.3f}", *x) : std::string("n/a");
  };
  // Squared errors of Box actions are often well under 1e-3: significant digits, not decimals.
  auto shown_mse = [](const std::optional<double>& x) {
    return x ? fmt::format("{:.3g}", *x) : std::string("n/a");
  };
  const std::string match =
      data.action_kind == ActionKind::kDiscrete
          ? fmt::format("validation top-1 {}, top-3 {}; test top-1 {}, top-3 {}",
                        shown(s.validation_top1), shown(s.validation_top3), shown(s.test_top1),
                        shown(s.test_top3))
          : fmt::format("validation action mse {}; test action mse {}",
                        shown_mse(s.validation_action_mse), shown_mse(s.test_action_mse));
  fmt::print("method {}: {} IRL iterations, stop {}, chosen policy {}; {}; {:.1f}s -> {}\n",
             s.method, s.iterations, s.stop_reason, s.chosen, match, s.seconds, opt.out);
}

struct RunEvalOptions {
  std::string env_id, run, model, expert, demos;
  int episodes = 100;
  uint64_t seed = 0;
  std::optional<double> gamma;
  bool json_output = false;
};

// The episodes top-k is measured on, and which set they are (EvalSettings::heldout_set).
struct HeldOut {
  Dataset data;
  std::string set;          // "test" or "validation"
  std::string description;  // for the printed line
};

// --demos FILE (held-out expert episodes: the test set); else a run's test episodes
// (IrlConfig::test_fraction), else its validation episodes, labelled validation since early
// stopping and policy selection have seen them.
// A run directory of `batchirl gmmil` (result.json's method), which trains on every demonstration
// (no held-out episodes) and records its discount in the TRPO table.
bool is_gmmil_run(const std::string& run) {
  const fs::path result = fs::path(run) / "result.json";
  if (run.empty() || !fs::exists(result)) return false;
  return reading_json(result.string(), [&] {
    const json j = json::parse(read_text_file(result));
    return j.is_object() && j.value("method", "") == "gmmil";
  });
}

std::optional<HeldOut> held_out_demos(const RunEvalOptions& opt) {
  if (!opt.demos.empty()) return HeldOut{load_dataset(opt.demos), "test", "held-out " + opt.demos};
  if (opt.run.empty() || is_gmmil_run(opt.run)) return std::nullopt;
  const std::string where = (fs::path(opt.run) / "result.json").string();
  return reading_json(where, [&]() -> std::optional<HeldOut> {
    json result = json::parse(read_text_file(where));
    const std::string data_path = result.value("data", "");
    if (data_path.empty() || !fs::exists(data_path)) return std::nullopt;
    Dataset data = load_dataset(data_path);
    const std::vector<int> test = result.value("test_episodes", std::vector<int>{});
    if (!test.empty()) return HeldOut{data.subset(test), "test", "the run's test episodes"};
    const std::vector<int> ids = result.value("validation_episodes", std::vector<int>{});
    return HeldOut{data.subset(ids), "validation", "the run's validation episodes"};
  });
}

// --gamma, else the discount the run was trained with (one per run: IrlConfig's dqn.gamma equals
// dsfn's and lstd's), else none: a single policy file records no discount.
std::optional<double> eval_gamma(const RunEvalOptions& opt) {
  if (opt.gamma || opt.run.empty()) return opt.gamma;
  const fs::path config = fs::path(opt.run) / "config.toml";
  if (!fs::exists(config)) return std::nullopt;
  if (is_gmmil_run(opt.run)) return il::load_gmmil_config(config).trpo.gamma;
  return load_irl_config(config).dqn.gamma;
}

void run_eval_command(const RunEvalOptions& opt) {
  require(opt.run.empty() != opt.model.empty(),
          "eval: give exactly one of --run DIR or --model FILE");
  auto env = make_env(opt.env_id);
  const EnvSpec& spec = env->spec();
  std::shared_ptr<const Policy> policy =
      opt.run.empty() ? load_policy_file(opt.model) : load_run_policy(opt.run);
  std::string expert_path = opt.expert.empty()
                                ? (fs::path("models/experts") / spec.id / "model.h5").string()
                                : opt.expert;
  std::shared_ptr<const Policy> expert;
  if (fs::exists(expert_path)) {
    expert = load_policy_file(expert_path);
  } else {
    require(opt.expert.empty(), "eval: --expert {}: no such file", opt.expert);
  }
  const std::optional<HeldOut> heldout = held_out_demos(opt);
  EvalSettings settings;
  settings.episodes = opt.episodes;
  settings.seed = opt.seed;
  settings.gamma = eval_gamma(opt);
  if (heldout) settings.heldout_set = heldout->set;
  const EvalResult r =
      evaluate(*env, *policy, expert.get(), heldout ? &heldout->data : nullptr, settings);
  json out = to_json(r);
  out["env"] = spec.id;
  out["episodes"] = opt.episodes;
  out["seed"] = opt.seed;
  out["heldout_episodes"] = heldout ? heldout->data.num_episodes() : 0;
  // Where the truth is known: the exact value of the policy beside the clinician's and the
  // optimum's, computed on the enumerated MDP rather than estimated from the rollouts.
  const bool sepsis = spec.id == "Sepsis-Sim-v2";
  if (sepsis) out.update(sepsis_true_values_json(*policy));
  if (opt.json_output) {
    fmt::print("{}\n", out.dump());
    return;
  }
  auto num = [&](const std::string& key) {
    return out[key].is_null() ? std::string("n/a") : fmt::format("{:.3f}", out[key].get<double>());
  };
  fmt::print("{}: {} episodes from seed {}: return {:.2f} ± {:.2f}\n", spec.id, opt.episodes,
             opt.seed, r.policy.mean, r.policy.std);
  fmt::print("  random {:.2f}, expert {}, normalised {}\n", r.random.mean, num("expert_return"),
             num("normalized_return"));
  if (r.discounted) {
    fmt::print("  discounted return (gamma {}): {:.3f}, expert {}, value error {}\n",
               r.discounted->gamma, r.discounted->policy.mean, num("expert_discounted_return"),
               num("value_error"));
  }
  if (sepsis) {
    fmt::print(
        "  true value (exact, {} steps) gamma 0.99 / 1: policy {} / {}, clinician {} / {}, "
        "optimal {} / {}, random {} / {}\n",
        out["true_value_horizon"].get<int>(), num("true_value_gamma_0.99"),
        num("true_value_gamma_1"), num("clinician_true_value_gamma_0.99"),
        num("clinician_true_value_gamma_1"), num("optimal_true_value_gamma_0.99"),
        num("optimal_true_value_gamma_1"), num("random_true_value_gamma_0.99"),
        num("random_true_value_gamma_1"));
  }
  if (heldout) {
    fmt::print("  {} action match on {} ({} episodes): top-1 {}, top-3 {}\n", heldout->set,
               heldout->description, heldout->data.num_episodes(), num(heldout->set + "_top1"),
               num(heldout->set + "_top3"));
  } else {
    fmt::print("  action match: n/a (no held-out episodes: give --demos)\n");
  }
}

}  // namespace

void add_irl_commands(CLI::App& app) {
  auto irl = std::make_shared<IrlOptions>();
  CLI::App* cmd = app.add_subcommand("irl", "Batch IRL / imitation from a dataset (no simulator)");
  cmd->add_option("--data", irl->data, "demonstrations (.h5 D4RL, Minari directory or .csv)")
      ->required();
  cmd->add_option("--method", irl->method,
                  fmt::format("{} (default tril+dsfn)", method_names_text()));
  cmd->add_option("--config", irl->config, "TOML settings (see experiments/)");
  cmd->add_option("--seed", irl->seed, "seed of every stage")->check(kSeedCheck);
  cmd->add_option("--out", irl->out, "run directory")->required();
  cmd->add_option("--task", irl->task,
                  "mimic-sepsis cohorts only: vaso5 (5 vasopressor bins, 46 features; default) or "
                  "full25 (5x5 fluid x vasopressor bins, 45 features)");
  cmd->add_flag("--keep-dose-features", irl->keep_dose_features,
                "mimic-sepsis cohorts only: keep the columns the action bins are cut from");
  cmd->add_flag("--quiet", irl->quiet, "no progress lines");
  cmd->add_flag("--resume", irl->resume,
                "continue a killed run in --out (same configuration): reuse TRIL and finished "
                "IRL iterations");
  cmd->callback([irl] { run_irl_command(*irl); });

  auto ev = std::make_shared<RunEvalOptions>();
  CLI::App* eval = app.add_subcommand("eval", "Evaluate a run or a policy in the simulator");
  eval->add_option("--env", ev->env_id, "Gymnasium id")->required();
  eval->add_option("--run", ev->run, "run directory of batchirl irl");
  eval->add_option("--model", ev->model, "a single policy file");
  eval->add_option("--expert", ev->expert, "expert model (default models/experts/ID/model.h5)");
  eval->add_option("--demos", ev->demos,
                   "held-out expert demonstrations (the test set) for action matching; default: "
                   "a run's test episodes, else its validation episodes (labelled so)");
  eval->add_option("--gamma", ev->gamma,
                   "discount for the discounted return and value error (default: the run's "
                   "gamma; none for --model)")
      ->check(kUnitInterval);
  eval->add_option("--episodes", ev->episodes, "rollouts")->capture_default_str()->check(kPositive);
  eval->add_option("--seed", ev->seed, "episode k starts from reset(seed + k)")
      ->check(kSeedCheck)
      ->capture_default_str();
  eval->add_flag("--json", ev->json_output, "one JSON object");
  eval->callback([ev] { run_eval_command(*ev); });
}

}  // namespace batchirl::cli
