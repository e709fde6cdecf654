// `batchirl irl` (the batch-IRL pipeline from a dataset) and `batchirl eval` (simulator rollouts
// and held-out action matching of a run or a single policy file).
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "batchirl/cli/commands.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/exp/irl_pipeline.h"

namespace batchirl::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct IrlOptions {
  std::string data, method, out, config;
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
  Dataset data = load_dataset(opt.data);
  IrlRunSummary s = run_irl(data, opt.data, config, opt.out, opt.resume);
  fmt::print(
      "method {}: {} IRL iterations, stop {}, chosen policy {}; validation top-1 {:.3f}, "
      "top-3 {}; {:.1f}s -> {}\n",
      s.method, s.iterations, s.stop_reason, s.chosen, s.validation_top1,
      s.validation_top3 ? fmt::format("{:.3f}", *s.validation_top3) : "n/a", s.seconds, opt.out);
}

struct EvalOptions {
  std::string env_id, run, model, expert, demos;
  int episodes = 100;
  uint64_t seed = 0;
  bool json_output = false;
};

// Held-out demonstrations: --demos FILE, else the validation episodes of the run's dataset.
std::optional<Dataset> held_out_demos(const EvalOptions& opt) {
  if (!opt.demos.empty()) return load_dataset(opt.demos);
  if (opt.run.empty()) return std::nullopt;
  json result = json::parse(read_text_file(fs::path(opt.run) / "result.json"));
  const std::string data_path = result.value("data", "");
  if (data_path.empty() || !fs::exists(data_path)) return std::nullopt;
  Dataset data = load_dataset(data_path);
  std::vector<int> ids = result.value("validation_episodes", std::vector<int>{});
  return data.subset(ids);
}

void run_eval_command(const EvalOptions& opt) {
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
  const std::optional<Dataset> demos = held_out_demos(opt);
  EvalSettings settings;
  settings.episodes = opt.episodes;
  settings.seed = opt.seed;
  const EvalResult r = evaluate(*env, *policy, expert.get(), demos ? &*demos : nullptr, settings);
  json out = to_json(r);
  out["env"] = spec.id;
  out["episodes"] = opt.episodes;
  out["seed"] = opt.seed;
  if (opt.json_output) {
    fmt::print("{}\n", out.dump());
    return;
  }
  auto num = [&](const char* key) {
    return out[key].is_null() ? std::string("n/a") : fmt::format("{:.3f}", out[key].get<double>());
  };
  fmt::print("{}: {} episodes from seed {}: return {:.2f} ± {:.2f}\n", spec.id, opt.episodes,
             opt.seed, r.policy.mean, r.policy.std);
  fmt::print("  random {:.2f}, expert {}, normalised {}\n", r.random.mean, num("expert_return"),
             num("normalized_return"));
  fmt::print("  held-out action match: top-1 {}, top-3 {}\n", num("top1"), num("top3"));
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
  cmd->add_option("--seed", irl->seed, "seed of every stage");
  cmd->add_option("--out", irl->out, "run directory")->required();
  cmd->add_flag("--quiet", irl->quiet, "no progress lines");
  cmd->add_flag("--resume", irl->resume,
                "continue a killed run in --out (same configuration): reuse TRIL and finished "
                "IRL iterations");
  cmd->callback([irl] { run_irl_command(*irl); });

  auto ev = std::make_shared<EvalOptions>();
  CLI::App* eval = app.add_subcommand("eval", "Evaluate a run or a policy in the simulator");
  eval->add_option("--env", ev->env_id, "Gymnasium id")->required();
  eval->add_option("--run", ev->run, "run directory of batchirl irl");
  eval->add_option("--model", ev->model, "a single policy file");
  eval->add_option("--expert", ev->expert, "expert model (default models/experts/ID/model.h5)");
  eval->add_option("--demos", ev->demos, "held-out demonstrations for action matching");
  eval->add_option("--episodes", ev->episodes, "rollouts")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  eval->add_option("--seed", ev->seed, "episode k starts from reset(seed + k)")
      ->capture_default_str();
  eval->add_flag("--json", ev->json_output, "one JSON object");
  eval->callback([ev] { run_eval_command(*ev); });
}

}  // namespace batchirl::cli
