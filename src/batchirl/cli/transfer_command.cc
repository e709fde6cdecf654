// `batchirl transfer`: online Double DQN in the simulator on a run's learned reward (or a random /
// zero control), evaluated on the true return (exp/transfer.h does the work).
#include <fmt/format.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "batchirl/cli/commands.h"
#include "batchirl/exp/transfer.h"
#include "batchirl/rl/expert_preset.h"

namespace batchirl::cli {
namespace {
using nlohmann::json;

struct TransferOptions {
  std::string env_id, run, reward = "learned", expert;
  int64_t steps = 0;  // 0 = the preset's max_steps
  int episodes = 100;
  uint64_t seed = 0;
  bool json_output = false;
  bool quiet = false;
  bool raw_scale = false;
};

void run_transfer_command(const TransferOptions& opt) {
  TransferRunOptions o;
  o.env_id = opt.env_id;
  o.run_dir = opt.run;
  o.reward = opt.reward;
  o.dqn = rl::expert_preset(opt.env_id);
  if (opt.steps > 0) o.dqn.max_steps = opt.steps;
  o.dqn.quiet = opt.quiet;
  o.episodes = opt.episodes;
  o.seed = opt.seed;
  o.expert = opt.expert;
  o.normalize_scale = !opt.raw_scale;
  const json j = run_transfer(o);
  if (opt.json_output) {
    fmt::print("{}\n", j.dump());
    return;
  }
  auto num = [&](const char* key) {
    return j[key].is_null() ? std::string("n/a") : fmt::format("{:.3f}", j[key].get<double>());
  };
  fmt::print("{} transfer of {} ({} reward ×{:.3g}, {}): {} DQN steps, {} episodes from seed {}\n",
             j["env"].get<std::string>(), opt.run, opt.reward, j["reward_scale"].get<double>(),
             j["features"].get<std::string>(), j["steps"].get<int64_t>(), opt.episodes, opt.seed);
  fmt::print("  true return {:.2f} ± {:.2f}; random {}, expert {}, normalised {}; {:.1f}s\n",
             j["mean_return"].get<double>(), j["std_return"].get<double>(), num("random_return"),
             num("expert_return"), num("normalized_return"), j["seconds"].get<double>());
}

}  // namespace

void add_transfer_command(CLI::App& app) {
  auto t = std::make_shared<TransferOptions>();
  CLI::App* cmd = app.add_subcommand(
      "transfer", "Train online DQN in the simulator on a run's learned reward; true return");
  cmd->add_option("--env", t->env_id, "Gymnasium id")->required();
  cmd->add_option("--run", t->run, "run directory of batchirl irl (tril+dsfn, lstd-mu, scirl)")
      ->required();
  cmd->add_option("--reward", t->reward,
                  "learned (wᵀφ of the run), random (a random unit w, same φ) or zero")
      ->capture_default_str();
  cmd->add_option("--steps", t->steps, "online DQN env steps (default: the env's expert preset)")
      ->check(kPositive);
  cmd->add_option("--episodes", t->episodes, "evaluation rollouts")
      ->capture_default_str()
      ->check(kPositive);
  cmd->add_option("--seed", t->seed, "DQN seed; evaluation episode k starts from reset(seed + k)")
      ->check(kSeedCheck)
      ->capture_default_str();
  cmd->add_option("--expert", t->expert, "expert model (default models/experts/ID/model.h5)");
  cmd->add_flag("--raw-scale", t->raw_scale,
                "train on wᵀφ as learned (default: rescaled to mean |r| = 1 on the run's batch)");
  cmd->add_flag("--json", t->json_output, "one JSON object (last line of stdout)");
  cmd->add_flag("--quiet", t->quiet, "no progress line");
  cmd->callback([t] { run_transfer_command(*t); });
}

}  // namespace batchirl::cli
