#include "batchirl/il/gmmil.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/dir_lock.h"
#include "batchirl/core/error.h"
#include "batchirl/core/progress.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/env/env.h"
#include "batchirl/env/hypercube_nav.h"
#include "batchirl/il/hypercube.h"
#include "batchirl/rl/dqn_checkpoint.h"
#include "batchirl/rl/rollout.h"
#include "batchirl/rl/trpo_policy.h"

namespace batchirl::il {
namespace fs = std::filesystem;
using nlohmann::json;

void validate(const GmmilSettings& s) {
  require(s.iterations >= 1, "iterations: must be >= 1, got {}", s.iterations);
  require(s.eval_episodes >= 1, "eval_episodes: must be >= 1, got {}", s.eval_episodes);
  require(s.checkpoint_every >= 0, "checkpoint_every: must be >= 0, got {}", s.checkpoint_every);
}

GmmilSettings load_gmmil_config(const fs::path& path) {
  return settings_from_json<GmmilSettings>(load_toml_as_json(path), path.string());
}

bool episodes_end_on_success(const std::string& env_id) {
  return env_id.starts_with("MountainCar") || env_id.starts_with("Acrobot") ||
         is_hypercube_env(env_id);
}

GmmilSettings gmmil_settings_as_run(const GmmilSettings& s, const std::string& env_id) {
  GmmilSettings r = s;
  r.trpo.iterations = s.iterations;
  r.trpo.seed = s.seed;
  r.mmd.seed = s.seed;
  r.mmd.favor_zero_expert_reward = s.reward_sign == RewardSign::kAuto
                                       ? episodes_end_on_success(env_id)
                                       : s.reward_sign == RewardSign::kFavorZero;
  // Reading the table back runs every validate (TRPO's and MMD's too) before anything is written.
  return settings_from_json<GmmilSettings>(settings_to_json(r), "settings");
}

namespace {

// One line to log.txt and, unless quiet, to stderr.
class Log {
 public:
  Log(const fs::path& path, bool quiet) : out_(path, std::ios::app), quiet_(quiet) {}
  template <typename... Args>
  void operator()(fmt::format_string<Args...> format, Args&&... args) {
    const std::string line = fmt::format(format, std::forward<Args>(args)...);
    out_ << line << '\n';
    out_.flush();
    if (!quiet_) std::fprintf(stderr, "%s\n", line.c_str());
  }

 private:
  std::ofstream out_;
  bool quiet_;
};

void check_data_fits(const EnvSpec& spec, const Dataset& expert, const std::string& data_path) {
  require(expert.num_transitions() > 0, "{}: no transitions", data_path);
  require(expert.obs_dim() == spec.obs_dim, "{}: observations have {} dimensions, {} has {}",
          data_path, expert.obs_dim(), spec.id, spec.obs_dim);
  require(expert.action_space().is_discrete() == spec.action_space.is_discrete() &&
              (spec.action_space.is_discrete() ? expert.num_actions == spec.num_actions
                                               : expert.act_dim() == spec.action_space.dim()),
          "{}: actions {} do not fit {}'s {}", data_path, expert.action_space().describe(), spec.id,
          spec.action_space.describe());
}

}  // namespace

GmmilRunSummary run_gmmil(const std::string& env_id, const Dataset& expert,
                          const std::string& data_path, const GmmilSettings& settings,
                          const fs::path& out_dir, bool resume) {
  const auto started = std::chrono::steady_clock::now();
  const EnvSpec spec = env_spec(env_id);  // Error listing the known ids
  check_data_fits(spec, expert, data_path);
  const GmmilSettings as_run = gmmil_settings_as_run(settings, env_id);
  // The reward's own checks (e.g. a constant expert sample) before the run directory exists.
  MmdReward reward(expert, spec.action_space, as_run.mmd);
  rl::TrpoTrainer trainer(spec, as_run.trpo);
  std::unique_ptr<Env> env = make_env(env_id);

  fs::create_directories(out_dir);
  const DirLock lock(out_dir, "gmmil --out");
  fs::create_directories(out_dir / "policies");
  fs::remove(out_dir / "result.json");  // a stale one would mark this run finished
  const fs::path checkpoint = out_dir / "checkpoint.h5";
  // What must agree between a checkpoint and the run resuming it: all but the run length, the
  // checkpoint cadence and the progress output.
  json fixed = settings_to_json(as_run);
  fixed["trpo"].erase("iterations");
  fixed["env"] = env_id;
  fixed["expert_transitions"] = expert.num_transitions();
  const std::initializer_list<const char*> may_change = {"iterations", "checkpoint_every", "quiet"};
  json history = json::array();
  if (resume && fs::exists(checkpoint)) {
    rl::read_dqn_checkpoint(checkpoint, "gmmil", [&](rl::DqnCheckpointReader& r) {
      rl::check_settings(r, fixed, may_change);
      trainer.read_state(r);
      const std::vector<double> m = r.doubles("mmd_state");
      require(m.size() == 2, "{}: mmd_state malformed", r.where());
      reward.restore({static_cast<int>(r.ints("mmd_calls", 1)[0]), m[0], m[1]});
      history = json::parse(r.text("history"));
    });
    require(trainer.iterations_done() <= as_run.iterations &&
                history.size() == static_cast<std::size_t>(trainer.iterations_done()),
            "{}: resume: the checkpoint has {} iterations, the run asks for {}",
            checkpoint.string(), trainer.iterations_done(), as_run.iterations);
  } else {
    fs::remove(checkpoint);
    if (!resume) fs::remove(out_dir / "log.txt");  // a fresh run's log starts empty
  }
  Log log(out_dir / "log.txt", as_run.quiet);
  write_text_atomically(out_dir / "config.toml",
                        fmt::format("# batchirl gmmil: configuration as run\n# env = {}\n"
                                    "# data = {}\n{}",
                                    env_id, data_path, json_to_toml(settings_to_json(as_run))));
  log("batchirl gmmil: {} from {} ({} episodes, {} transitions; {} expert points after "
      "subsampling every {}), {} iterations, seed {}, reward {}",
      env_id, data_path, expert.num_episodes(), expert.num_transitions(), reward.expert_points(),
      as_run.mmd.data_subsample, as_run.iterations, as_run.seed,
      as_run.mmd.favor_zero_expert_reward ? "favour-zero (<= 0)" : "positive (>= 0)");

  if (trainer.iterations_done() > 0)
    log("resume: continuing after iteration {} from {}", trainer.iterations_done() - 1,
        checkpoint.string());
  Progress progress("gmmil", static_cast<uint64_t>(as_run.iterations), as_run.quiet);
  const rl::TrpoRewardFn hook = [&](const RowMatrixF& obs, const ActionBatch& acts,
                                    std::vector<double>& r) { reward(obs, acts, r); };
  for (int it = trainer.iterations_done(); it < as_run.iterations; ++it) {
    const rl::TrpoIterationStats st = trainer.iterate(*env, hook);
    history.push_back({{"iteration", it},
                       {"mmd2", reward.mmd2()},
                       {"sigma_pi", reward.sigmas()[0]},
                       {"sigma_e", reward.sigmas()[1]},
                       {"mean_return", st.mean_return},
                       {"mean_length", st.mean_length},
                       {"episodes", st.episodes},
                       {"steps", st.steps},
                       {"mean_reward", st.mean_reward},
                       {"kl", st.kl},
                       {"entropy", st.entropy},
                       {"step_accepted", st.step_accepted},
                       {"seconds", st.seconds}});
    log("iteration {:4d}: MMD² {:.5g}, σ_π {:.4g}, true return {:.2f}, length {:.1f}, KL {:.2e}, "
        "entropy {:.3f}, {:.2f}s",
        it, reward.mmd2(), reward.sigmas()[0], st.mean_return, st.mean_length, st.kl, st.entropy,
        st.seconds);
    progress.update(static_cast<uint64_t>(it + 1),
                    fmt::format("MMD² {:.4g}, return {:.1f}", reward.mmd2(), st.mean_return));
    if (as_run.checkpoint_every > 0 &&
        ((it + 1) % as_run.checkpoint_every == 0 || it + 1 == as_run.iterations)) {
      rl::write_dqn_checkpoint(checkpoint, "gmmil", [&](rl::DqnCheckpointWriter& w) {
        rl::write_settings(w, fixed, may_change);
        trainer.write_state(w);
        const MmdReward::State ms = reward.state();
        w.ints("mmd_calls", {ms.calls});
        w.doubles("mmd_state", {ms.sigma_pi, ms.last_positive_mmd2});
        w.text("history", history.dump());
      });
    }
  }
  progress.finish();

  const fs::path policy_rel = "policies/gmmil.h5";
  rl::save_trpo_policy(
      out_dir / policy_rel, trainer.model(), trainer.normalizer(),
      json{{"method", "gmmil"}, {"env", env_id}, {"iterations", as_run.iterations}}.dump());
  const std::shared_ptr<Policy> policy = trainer.policy();

  GmmilRunSummary summary;
  summary.iterations = as_run.iterations;
  summary.final_mmd2 = reward.mmd2();
  summary.policy_path = out_dir / policy_rel;
  const uint64_t eval_seed = 1'000'000'000ULL + as_run.seed;  // apart from training's resets
  RolloutSettings rs;
  rs.episodes = as_run.eval_episodes;
  rs.seed = eval_seed;
  rs.stochastic = as_run.eval_stochastic;
  rs.action_seed = eval_seed ^ 0x6576616cULL;
  auto eval_env = make_env(env_id);
  const ReturnStats ret = rollout_returns(*eval_env, *policy, rs);
  summary.eval_mean_return = ret.mean;
  json evaluation = {{"episodes", as_run.eval_episodes},
                     {"stochastic", as_run.eval_stochastic},
                     {"mean_return", ret.mean},
                     {"std_return", ret.std}};
  summary.normalized_time_to_goal = std::numeric_limits<double>::quiet_NaN();
  if (is_hypercube_env(env_id)) {
    const TimeToGoal mine = policy_time_to_goal(env_id, *policy, as_run.eval_episodes, eval_seed,
                                                as_run.eval_stochastic);
    const TimeToGoal expert_t =
        hypercube_expert_time_to_goal(env_id, as_run.eval_episodes, eval_seed);
    summary.normalized_time_to_goal =
        batchirl::normalized_time_to_goal(mine.mean_steps, expert_t.mean_steps);
    summary.reached_fraction = mine.reached_fraction;
    evaluation["mean_steps_to_goal"] = mine.mean_steps;
    evaluation["expert_mean_steps_to_goal"] = expert_t.mean_steps;
    evaluation["normalized_time_to_goal"] = summary.normalized_time_to_goal;
    evaluation["reached_fraction"] = mine.reached_fraction;
    log("evaluation: {} episodes, time to goal {:.2f} steps vs the expert's {:.2f}: normalised "
        "{:.3f}, reached {:.0f}%",
        as_run.eval_episodes, mine.mean_steps, expert_t.mean_steps, summary.normalized_time_to_goal,
        100 * mine.reached_fraction);
  }
  log("evaluation: mean true return {:.2f} ± {:.2f} over {} episodes", ret.mean, ret.std,
      as_run.eval_episodes);
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  json result = {{"method", "gmmil"},
                 {"env", env_id},
                 {"data", data_path},
                 {"iterations", as_run.iterations},
                 {"final_mmd2", summary.final_mmd2},
                 {"expert_points", reward.expert_points()},
                 {"evaluation", evaluation},
                 {"history", history},
                 {"seconds", summary.seconds},
                 {"final_policy", {{"kind", "file"}, {"path", policy_rel.string()}}}};
  // result.json last: its presence marks a finished run.
  write_text_atomically(out_dir / "result.json", result.dump(2));
  return summary;
}

}  // namespace batchirl::il
