// `batchirl env ...`: verify a reference CSV against the Gymnasium-exact envs, list the envs, and
// record episodes of a policy as a dataset.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "batchirl/cli/commands.h"
#include "batchirl/cli/policy_loader.h"
#include "batchirl/data/io.h"
#include "batchirl/data/summary.h"
#include "batchirl/env/env.h"
#include "batchirl/env/reference_replay.h"
#include "batchirl/eval/collect.h"

namespace batchirl::cli {
namespace {

struct VerifyOptions {
  std::string env_id;
  std::string file;
};

// Exit 0 when every row matches, 1 on mismatches; a malformed file throws Error (exit 2).
void run_verify(const VerifyOptions& opt) {
  const ReplayReport report = replay_reference_csv(opt.env_id, opt.file);
  fmt::print("{}: {} rows checked, {} mismatches ({})\n", opt.file, report.rows_checked,
             report.mismatches, opt.env_id);
  for (const auto& m : report.first_mismatches) fmt::print("  {}\n", m);
  std::fflush(stdout);
  if (report.mismatches > 0) std::exit(1);
}

void run_list() {
  fmt::print("{:<16} {:>7} {:>7} {:>9} {:>9}\n", "id", "obs_dim", "actions", "max_steps",
             "threshold");
  for (const auto& id : env_ids()) {
    const EnvSpec s = env_spec(id);
    // Discrete: the number of actions; a Box: the space, e.g. Box(-1, 1, (2,)).
    const std::string actions =
        s.action_space.is_box() ? s.action_space.describe() : std::to_string(s.num_actions);
    fmt::print("{:<16} {:>7} {:>7} {:>9} {:>9}\n", s.id, s.obs_dim, actions, s.max_episode_steps,
               s.reward_threshold);
  }
}

struct RolloutOptions {
  std::string env_id;
  std::string policy = "random";
  int episodes = 10;
  uint64_t seed = 0;
  bool stochastic = false;
  std::string out;
};

void run_rollout(const RolloutOptions& opt) {
  auto env = make_env(opt.env_id);
  auto policy = load_policy_for_env(opt.policy, env->spec());
  RolloutSettings settings;
  settings.episodes = opt.episodes;
  settings.seed = opt.seed;
  // The random policy samples by definition; a model acts greedily unless --stochastic.
  settings.stochastic = opt.stochastic || opt.policy == "random";
  Dataset data = collect_episodes(*env, *policy, settings);
  save_dataset(opt.out, data);
  fmt::print("wrote {}\n{}", opt.out, to_text(summarize(data)));
}

}  // namespace

void add_env_commands(CLI::App& app) {
  CLI::App* env = app.add_subcommand("env", "Environments (Gymnasium-exact)");
  env->require_subcommand(1);

  auto verify_opt = std::make_shared<VerifyOptions>();
  CLI::App* verify =
      env->add_subcommand("verify", "Replay a Gymnasium reference CSV one step per row");
  verify->add_option("--env", verify_opt->env_id, "Gymnasium id, e.g. CartPole-v1")->required();
  verify->add_option("file", verify_opt->file, "reference CSV")->required();
  verify->callback([verify_opt] { run_verify(*verify_opt); });

  CLI::App* list = env->add_subcommand("list", "List the environments");
  list->callback([] { run_list(); });

  auto roll = std::make_shared<RolloutOptions>();
  CLI::App* rollout = env->add_subcommand("rollout", "Record episodes of a policy as a dataset");
  rollout->add_option("--env", roll->env_id, "Gymnasium id")->required();
  rollout->add_option("--policy", roll->policy, "'random' or a model file (.h5)")
      ->capture_default_str();
  rollout->add_option("--episodes", roll->episodes, "number of episodes")
      ->capture_default_str()
      ->check(kPositive);
  rollout->add_option("--seed", roll->seed, "episode k starts from reset(seed + k)")
      ->check(kSeedCheck)
      ->capture_default_str();
  rollout->add_flag("--stochastic", roll->stochastic, "sample actions from the policy");
  rollout->add_option("--out", roll->out, "output dataset (.h5 D4RL, .csv, or a Minari directory)")
      ->required();
  rollout->callback([roll] { run_rollout(*roll); });
}

}  // namespace batchirl::cli
