// `batchirl demo`: the README's main job on a built-in default. Rolls a random policy out on each
// environment, writes one dataset per environment, reads it back and prints its summary.
#include <fmt/format.h>

#include <filesystem>
#include <memory>

#include "batchirl/cli/commands.h"
#include "batchirl/data/io.h"
#include "batchirl/data/summary.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"

namespace batchirl::cli {
namespace {

struct DemoOptions {
  std::string out = "runs/demo";
  int episodes = 10;
  uint64_t seed = 0;
};

void run_demo(const DemoOptions& opt) {
  fmt::print("{:<16} {:>8} {:>11} {:>14} {:>10}  {}\n", "env", "episodes", "transitions", "return",
             "terminated", "file");
  for (const auto& id : env_ids()) {
    auto env = make_env(id);
    RandomPolicy policy(env->spec().obs_dim, env->spec().num_actions);
    RolloutSettings settings;
    settings.episodes = opt.episodes;
    settings.seed = opt.seed;
    settings.stochastic = true;
    const std::filesystem::path file = std::filesystem::path(opt.out) / (id + "-random.h5");
    save_dataset(file, collect_episodes(*env, policy, settings));
    const DatasetSummary s = summarize(load_dataset(file));
    fmt::print("{:<16} {:>8} {:>11} {:>7.1f} ± {:<5.1f} {:>10}  {}\n", id, s.episodes,
               s.transitions, s.return_mean, s.return_std, s.terminated, file.string());
  }
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* demo = app.add_subcommand("demo", "Run the built-in default job");
  demo->add_option("--out", opt->out, "output directory")->capture_default_str();
  demo->add_option("--episodes", opt->episodes, "episodes per environment")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  demo->add_option("--seed", opt->seed, "seed")->capture_default_str();
  demo->callback([opt] { run_demo(*opt); });
}

}  // namespace batchirl::cli
