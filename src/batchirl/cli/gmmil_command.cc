// `batchirl gmmil`: Generative Moment Matching Imitation Learning in a simulator (il/gmmil.h),
// from expert demonstrations; a thin layer over il::run_gmmil.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "batchirl/cli/commands.h"
#include "batchirl/data/io.h"
#include "batchirl/il/gmmil.h"

namespace batchirl::cli {
namespace {

struct GmmilOptions {
  std::string env_id, data, out, config;
  std::optional<int> iterations;
  std::optional<uint64_t> seed;
  bool quiet = false;
  bool resume = false;
};

void run_gmmil_command(const GmmilOptions& opt) {
  il::GmmilSettings settings;
  if (!opt.config.empty()) settings = il::load_gmmil_config(opt.config);
  if (opt.iterations) settings.iterations = *opt.iterations;
  if (opt.seed) settings.seed = *opt.seed;
  settings.quiet = settings.quiet || opt.quiet;
  env_spec(opt.env_id);  // an unknown id fails before the data is read
  const Dataset data = load_dataset(opt.data);
  const il::GmmilRunSummary s =
      il::run_gmmil(opt.env_id, data, opt.data, settings, opt.out, opt.resume);
  const std::string ttg = std::isnan(s.normalized_time_to_goal)
                              ? std::string()
                              : fmt::format(", time to goal {:.3f}× the expert's (reached {:.0f}%)",
                                            s.normalized_time_to_goal, 100 * s.reached_fraction);
  fmt::print("gmmil on {}: {} iterations, final MMD² {:.4g}, return {:.2f}{}; {:.1f}s -> {}\n",
             opt.env_id, s.iterations, s.final_mmd2, s.eval_mean_return, ttg, s.seconds, opt.out);
}

}  // namespace

void add_gmmil_command(CLI::App& app) {
  auto opt = std::make_shared<GmmilOptions>();
  CLI::App* cmd = app.add_subcommand(
      "gmmil", "GMMIL: TRPO on the MMD reward against expert demonstrations (needs the simulator)");
  cmd->add_option("--env", opt->env_id, "environment id (see env list)")->required();
  cmd->add_option("--data", opt->data, "expert demonstrations (.h5 D4RL, Minari directory or .csv)")
      ->required();
  cmd->add_option("--out", opt->out, "run directory")->required();
  cmd->add_option("--iterations", opt->iterations, "TRPO iterations (default 300)")
      ->check(kPositive);
  cmd->add_option("--seed", opt->seed, "seed of every part")->check(kSeedCheck);
  cmd->add_option("--config", opt->config, "TOML settings (tables trpo, mmd)");
  cmd->add_flag("--quiet", opt->quiet, "no progress lines");
  cmd->add_flag("--resume", opt->resume,
                "continue a killed run in --out from its checkpoint (same settings; --iterations "
                "may grow)");
  cmd->callback([opt] { run_gmmil_command(*opt); });
}

}  // namespace batchirl::cli
