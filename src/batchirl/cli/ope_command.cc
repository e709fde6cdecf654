// `batchirl ope`: off-policy evaluation (FQE, weighted per-decision IS) of a run's final policy on
// a dataset file, no simulator (exp/ope.h does the work).
#include <fmt/format.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "batchirl/cli/commands.h"
#include "batchirl/exp/ope.h"

namespace batchirl::cli {
namespace {
using nlohmann::json;

struct OpeOptions {
  OpeRunOptions run;
  double gamma = 0.0;
  CLI::Option* gamma_option = nullptr;  // given or not (the run's γ)
  int bootstrap = 200;                  // FQE's and WIS's alike
  bool json_output = false;
};

// A number of r, or n/a where it is null or absent (a mixture has no single ESS or residual).
std::string num(const json& r, const char* key) {
  return !r.contains(key) || r[key].is_null() ? std::string("n/a")
                                              : fmt::format("{:.4g}", r[key].get<double>());
}

std::string interval(const json& r) {
  return fmt::format("{} [{}, {}]", num(r, "estimate"), num(r, "ci_low"), num(r, "ci_high"));
}

void run_ope_command(OpeOptions& opt) {
  if (opt.gamma_option->count() > 0) opt.run.gamma = opt.gamma;
  opt.run.fqe.bootstrap = opt.run.wis.bootstrap = opt.bootstrap;
  const json j = run_ope(opt.run);
  // On stderr, so that it shows with --json too and never mixes into the JSON line.
  if (j["support"]["warning"].is_string())
    fmt::print(stderr, "batchirl: warning: {}\n", j["support"]["warning"].get<std::string>());
  if (opt.json_output) {
    fmt::print("{}\n", j.dump());
    return;
  }
  const std::string seen = j["seen_by_run"].is_null()
                               ? "unknown to the run"
                               : fmt::format("{} seen by the run", j["seen_by_run"].get<int>());
  fmt::print(
      "ope of {} ({}, policy {}, {}) on {}: {} {} episodes ({}), {} reward, γ {} (from {})\n",
      j["run"].get<std::string>(), j["run_method"].get<std::string>(),
      j["policy"].get<std::string>(), j["acting"].get<std::string>(), j["data"].get<std::string>(),
      j["episode_count"].get<int>(), j["episodes"].get<std::string>(), seen,
      j["reward"].get<std::string>(), j["gamma"].get<double>(), j["gamma_from"].get<std::string>());
  const json& sup = j["support"];
  fmt::print("  support: the policy's action is the logged one in {:.1f}% of states{}\n",
             100 * sup["logged_action_share"].get<double>(),
             sup["behaviour_supported_share"].is_number()
                 ? fmt::format("; {:.1f}% of its probability on actions the behaviour model "
                               "gives ≥ {}",
                               100 * sup["behaviour_supported_share"].get<double>(),
                               sup["threshold"].get<double>())
                 : std::string());
  if (j.contains("fqe")) {
    const json& f = j["fqe"];
    fmt::print("  fqe  {}  {:.0f}% CI, {}; horizon {}; Bellman RMSE {}; {:.1f}s\n", interval(f),
               100 * f["ci_level"].get<double>(), f["ci"].get<std::string>(),
               f["horizon"].get<std::string>(), num(f, "bellman_rmse"), f["seconds"].get<double>());
  }
  if (j.contains("wis")) {
    const json& w = j["wis"];
    // Where every weight has died before the longest episode ends, the horizon is shorter.
    const std::string steps =
        w.contains("weighted_steps") &&
                w["weighted_steps"].get<int>() < w["longest_episode"].get<int>()
            ? fmt::format("; weights alive for only {} of {} steps", w["weighted_steps"].get<int>(),
                          w["longest_episode"].get<int>())
            : std::string();
    fmt::print("  wis  {}  {:.0f}% CI, {}; ESS {} of {} episodes{}; behaviour {} ({}); {:.1f}s\n",
               interval(w), 100 * w["ci_level"].get<double>(), w["ci"].get<std::string>(),
               num(w, "ess"), w["episodes"].get<int>(), steps,
               j["behaviour"]["kind"].get<std::string>(), j["behaviour"]["file"].get<std::string>(),
               w["seconds"].get<double>());
    if (w.contains("note")) fmt::print("       {}\n", w["note"].get<std::string>());
  }
}

}  // namespace

void add_ope_command(CLI::App& app) {
  auto o = std::make_shared<OpeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "ope", "Off-policy evaluation of a run's policy from a dataset alone: FQE and weighted IS");
  cmd->add_option("--data", o->run.data, "dataset file (D4RL, Minari, CSV, mimic_sepsis)")
      ->required();
  cmd->add_option("--run", o->run.run_dir, "run directory of batchirl irl")->required();
  cmd->add_option("--method", o->run.method, "fqe, wis or both")->capture_default_str();
  cmd->add_option("--reward", o->run.reward,
                  "recorded or learned (default: recorded unless it is constant, then the run's "
                  "learned reward)");
  cmd->add_option("--behaviour", o->run.behaviour,
                  "WIS's behaviour policy: pi0 (the run's tril.h5), bc, or a policy file")
      ->capture_default_str();
  o->gamma_option = cmd->add_option("--gamma", o->gamma, "discount in [0, 1) (default: the run's)");
  cmd->add_option("--episodes", o->run.episodes,
                  "test (the episodes the run did not see; default where known) or all");
  cmd->add_option("--iterations", o->run.fqe.iterations, "FQE gradient steps")
      ->capture_default_str()
      ->check(kPositive);
  cmd->add_option("--bootstrap", o->bootstrap, "bootstrap resamples for the intervals")
      ->capture_default_str()
      ->check(kPositive);
  cmd->add_option("--seed", o->run.seed, "FQE's and the bootstrap's seed")
      ->check(kSeedCheck)
      ->capture_default_str();
  cmd->add_flag("--keep-dose-features", o->run.keep_dose_features,
                "mimic-sepsis cohorts: as the run was given them (the task comes from the run)");
  cmd->add_flag("--stochastic", o->run.stochastic,
                "evaluate π(·|s) as given (default: greedy, as batchirl eval acts with it)");
  cmd->add_flag("--json", o->json_output, "one JSON object (last line of stdout)");
  cmd->callback([o] { run_ope_command(*o); });
}

}  // namespace batchirl::cli
