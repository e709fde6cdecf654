// `batchirl expert train|eval` (online Double DQN experts, thesis §4.5.2; TRPO experts for Box
// actions, e.g. Reacher-v5) and `batchirl demos` (greedy or softmax(Q/τ) expert demonstrations of
// several sizes, Gymnasium seeds seed + k, optionally only episodes at the expert's level and every
// K-th step, the strict-batch protocol; or Sepsis-Sim-v2's clinician, which samples its actions
// and sees the hidden diabetes flag).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batchirl/cli/commands.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/progress.h"
#include "batchirl/core/settings.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/io.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/eval/sepsis.h"
#include "batchirl/il/hypercube.h"
#include "batchirl/methods/method.h"
#include "batchirl/rl/expert_preset.h"
#include "batchirl/rl/online_dqn.h"
#include "batchirl/rl/q_policy.h"
#include "batchirl/rl/rollout.h"
#include "batchirl/rl/softmax_q_policy.h"
#include "batchirl/rl/trpo_expert.h"
#include "batchirl/rl/trpo_policy.h"

namespace batchirl::cli {

namespace {

// Any policy file batchirl writes (a Double DQN expert's Q-network, a TRPO policy, ...); it must
// fit the environment, else Error naming the model file.
std::shared_ptr<const Policy> load_expert(const std::string& path, const EnvSpec& spec) {
  require(std::filesystem::exists(path), "{}: no such model file", path);
  auto policy = load_policy_file(path);
  if (policy->action_space().is_discrete() && spec.action_space.is_discrete()) {
    require(policy->obs_dim() == spec.obs_dim && policy->num_actions() == spec.num_actions,
            "{}: model has {} inputs and {} actions but {} has {} and {}", path, policy->obs_dim(),
            policy->num_actions(), spec.id, spec.obs_dim, spec.num_actions);
  } else {
    require(policy->obs_dim() == spec.obs_dim &&
                policy->action_space().same_kind_and_size(spec.action_space),
            "{}: model has {} inputs and actions {} but {} has {} and {}", path, policy->obs_dim(),
            policy->action_space().describe(), spec.id, spec.obs_dim, spec.action_space.describe());
  }
  return policy;
}

struct TrainOptions {
  std::string env_id, out, config, algo = "auto";
  uint64_t seed = 0;
  int64_t max_steps = 0;  // 0 = preset
  bool resume = false;
  bool quiet = false;
  uint64_t eval_seed = 0;
};

std::filesystem::path make_out_dir(const std::string& out) {
  const std::filesystem::path dir(out);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  require(!ec && std::filesystem::is_directory(dir), "{}: cannot create output directory: {}", out,
          ec.message());
  return dir;
}

// TRPO on the env's own reward (rl/trpo.h), the preset of rl/trpo_expert.h; the final policy is
// the expert, evaluated greedily (its mean action) on reset(eval_seed + k), k < 100.
void run_train_trpo(const TrainOptions& opt) {
  std::unique_ptr<Env> env = make_env(opt.env_id);
  require(!opt.resume,
          "expert train: --resume is for Double DQN experts (a TRPO expert has no checkpoint; "
          "run it again)");
  rl::TrpoSettings s = rl::trpo_expert_preset(opt.env_id);
  if (!opt.config.empty()) s = settings_from_json(load_toml_as_json(opt.config), opt.config, s);
  s.seed = opt.seed;
  if (opt.max_steps > 0)
    s.iterations = static_cast<int>((opt.max_steps + s.batch_steps - 1) / s.batch_steps);
  rl::validate(s);
  const std::filesystem::path dir = make_out_dir(opt.out);
  write_text_atomically(dir / "config.toml", json_to_toml(settings_to_json(s)));

  rl::TrpoTrainer trainer(env->spec(), s);
  Progress progress("trpo expert", static_cast<uint64_t>(s.iterations), opt.quiet);
  nlohmann::json history = nlohmann::json::array();
  const auto stats = trainer.train(*env, {}, [&](const rl::TrpoIterationStats& st) {
    history.push_back({{"iteration", st.iteration},
                       {"total_steps", st.total_steps},
                       {"mean_return", st.mean_return},
                       {"entropy", st.entropy},
                       {"kl", st.kl}});
    progress.update(static_cast<uint64_t>(st.iteration + 1),
                    fmt::format("return {:.2f}, entropy {:.3f}", st.mean_return, st.entropy));
  });
  progress.finish();
  const double seconds = progress.elapsed_seconds();
  const std::shared_ptr<Policy> policy = trainer.policy();

  RolloutSettings rs;
  rs.episodes = 100;
  rs.seed = opt.eval_seed;
  const ReturnStats final_eval = rollout_returns(*env, *policy, rs);
  const double threshold = env->spec().reward_threshold;
  nlohmann::json summary = {
      {"env", opt.env_id},
      {"algo", "trpo"},
      {"seed", s.seed},
      {"iterations", trainer.iterations_done()},
      {"steps", trainer.total_steps()},
      {"wall_seconds", seconds},
      {"threshold", threshold},
      {"last_iteration_return", stats.empty() ? 0.0 : stats.back().mean_return},
      {"eval",
       {{"episodes", rs.episodes},
        {"seed", rs.seed},
        {"greedy", true},
        {"mean_return", final_eval.mean},
        {"std_return", final_eval.std}}},
      {"passed", final_eval.mean >= threshold},
      {"settings", settings_to_json(s)},
      {"training", history},
  };
  rl::save_trpo_policy(dir / "model.h5", trainer.model(), trainer.normalizer(),
                       nlohmann::json{{"method", "trpo-expert"},
                                      {"env", opt.env_id},
                                      {"seed", s.seed},
                                      {"iterations", trainer.iterations_done()},
                                      {"steps", trainer.total_steps()}}
                           .dump());
  write_text_atomically(dir / "summary.json", summary.dump(2) + "\n");
  fmt::print(
      "{}: TRPO, {} iterations, {} steps, {:.1f} s; eval over {} episodes: {:.2f} ± {:.2f} "
      "(threshold {}{})\n",
      opt.env_id, trainer.iterations_done(), trainer.total_steps(), seconds, rs.episodes,
      final_eval.mean, final_eval.std, threshold,
      final_eval.mean >= threshold ? ", passed" : ", NOT reached");
}

void run_train(const TrainOptions& opt) {
  const EnvSpec spec = env_spec(opt.env_id);  // Error listing the known ids
  const std::string algo =
      opt.algo != "auto" ? opt.algo : (spec.action_space.is_box() ? "trpo" : "dqn");
  if (algo == "trpo") return run_train_trpo(opt);
  require(spec.action_space.is_discrete(),
          "expert train: {} has Box actions {}; Double DQN needs Discrete ones (--algo trpo)",
          spec.id, spec.action_space.describe());
  std::unique_ptr<Env> env = make_env(opt.env_id);
  rl::OnlineDqnSettings s = rl::expert_preset(opt.env_id);
  if (!opt.config.empty()) s = rl::load_online_dqn_settings_toml(opt.config, s);
  s.seed = opt.seed;
  if (opt.max_steps > 0) s.max_steps = opt.max_steps;
  if (std::isnan(s.target_return)) s.target_return = env->spec().reward_threshold;
  s.quiet = opt.quiet;
  const std::filesystem::path dir = make_out_dir(opt.out);
  std::error_code ec;
  s.checkpoint_path = dir / "checkpoint.h5";
  rl::validate(s);
  write_text_atomically(dir / "config.toml", json_to_toml(settings_to_json(s)));

  std::unique_ptr<rl::OnlineDqn> dqn;
  if (opt.resume) {
    require(std::filesystem::exists(s.checkpoint_path), "--resume: no checkpoint at {}",
            s.checkpoint_path.string());
    dqn = rl::OnlineDqn::resume(*env, s, s.checkpoint_path);
  } else {
    dqn = std::make_unique<rl::OnlineDqn>(*env, s);
  }
  const bool solved = dqn->run();
  const auto best = dqn->best_policy();

  // Held-out check: start states reset(eval_seed + k), k < 100, unlike the in-training ones.
  RolloutSettings rs;
  rs.episodes = 100;
  rs.seed = opt.eval_seed;
  const ReturnStats final_eval = rollout_returns(*env, *best, rs);

  nlohmann::json evals = nlohmann::json::array();
  for (const rl::EvalPoint& e : dqn->evaluations())
    evals.push_back({{"step", e.step}, {"episodes", e.episodes}, {"mean", e.mean}, {"std", e.std}});
  nlohmann::json summary = {
      {"env", opt.env_id},
      {"seed", s.seed},
      {"steps", dqn->steps()},
      {"episodes", dqn->episodes()},
      {"gradient_steps", dqn->gradient_steps()},
      {"wall_seconds", dqn->wall_seconds()},
      {"threshold", dqn->target_return()},
      {"solved_during_training", solved},
      {"eval",
       {{"episodes", rs.episodes},
        {"seed", rs.seed},
        {"mean_return", final_eval.mean},
        {"std_return", final_eval.std}}},
      {"passed", final_eval.mean >= dqn->target_return()},
      // The target may be above Gymnasium's threshold (CartPole-v1, LunarLander-v3): whether the
      // held-out evaluation solves the env is recorded apart from whether it met the target.
      {"reward_threshold", env->spec().reward_threshold},
      {"solved", final_eval.mean >= env->spec().reward_threshold},
      {"settings", settings_to_json(s)},
      {"training_evaluations", evals},
  };
  best->save(dir / "model.h5", summary.dump());
  write_text_atomically(dir / "summary.json", summary.dump(2) + "\n");
  std::filesystem::remove(s.checkpoint_path, ec);
  fmt::print(
      "{}: {} steps, {:.1f} s; eval over {} episodes: {:.2f} ± {:.2f} (threshold {}{}{})\n",
      opt.env_id, dqn->steps(), dqn->wall_seconds(), rs.episodes, final_eval.mean, final_eval.std,
      dqn->target_return(), final_eval.mean >= dqn->target_return() ? ", passed" : ", NOT reached",
      dqn->target_return() == env->spec().reward_threshold
          ? ""
          : fmt::format("; Gymnasium's {}: {}", env->spec().reward_threshold,
                        final_eval.mean >= env->spec().reward_threshold ? "solved" : "not solved"));
}

struct EvalOptions {
  std::string env_id, model;
  int episodes = 100;
  uint64_t seed = 0;
  bool json = false;
};

void run_eval(const EvalOptions& opt) {
  std::unique_ptr<Env> env = make_env(opt.env_id);
  const auto policy = load_expert(opt.model, env->spec());
  require(opt.episodes > 0, "--episodes must be positive, got {}", opt.episodes);
  RolloutSettings rs;
  rs.episodes = opt.episodes;
  rs.seed = opt.seed;
  const ReturnStats r = rollout_returns(*env, *policy, rs);
  if (opt.json) {
    nlohmann::json j = {{"env", opt.env_id},
                        {"episodes", opt.episodes},
                        {"mean_return", r.mean},
                        {"std_return", r.std},
                        {"seed", opt.seed}};
    fmt::print("{}\n", j.dump());
  } else {
    fmt::print("{}: {:.2f} ± {:.2f} over {} episodes (seed {})\n", opt.env_id, r.mean, r.std,
               opt.episodes, opt.seed);
  }
}

// "1,10,100" → {1, 10, 100}; Error on anything but positive integers.
std::vector<int> parse_sizes(const std::string& text) {
  std::vector<int> sizes;
  std::size_t pos = 0;
  while (true) {
    const std::size_t comma = text.find(',', pos);
    const std::string item = text.substr(pos, comma == std::string::npos ? comma : comma - pos);
    const bool digits =
        !item.empty() && item.size() <= 9 &&
        std::all_of(item.begin(), item.end(), [](char c) { return c >= '0' && c <= '9'; });
    require(digits && std::stoi(item) > 0,
            "--episodes: '{}' is not a comma-separated list of positive integers (bad item '{}')",
            text, item);
    sizes.push_back(std::stoi(item));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return sizes;
}

struct DemosOptions {
  std::string env_id, model, policy, episodes = "1,10,100,1000", out;
  uint64_t seed = 0;
  double tau = 0.0, min_return = 0.0;
  int subsample = 1, subsample_offset = 0;
  bool no_next_obs = false;
  const CLI::Option* tau_opt = nullptr;         // given?
  const CLI::Option* min_return_opt = nullptr;  // given?
};

// --min-return runs at most this many episodes per one requested.
constexpr int kMinReturnAttemptsPerEpisode = 20;

void run_demos(const DemosOptions& opt) {
  // Every setting is checked before the output directory is touched.
  const bool softmax = opt.policy == "softmax";
  if (softmax) {
    require(!opt.model.empty(),
            "demos: --policy softmax samples from the Q-network of --model FILE; give --model");
  } else {
    require(opt.model.empty() != opt.policy.empty(),
            "demos: give exactly one of --model FILE or --policy clinician|expert (or --policy "
            "softmax with --model)");
  }
  const bool tau_given = opt.tau_opt != nullptr && opt.tau_opt->count() > 0;
  require(!tau_given || softmax, "demos: --tau is the temperature of --policy softmax");
  if (softmax) {
    require(tau_given, "demos: --policy softmax needs --tau T (a ~ softmax(Q/T))");
    require(std::isfinite(opt.tau) && opt.tau > 0, "demos: --tau must be finite and > 0, got {}",
            opt.tau);
  }
  const bool filter = opt.min_return_opt != nullptr && opt.min_return_opt->count() > 0;
  require(!filter || std::isfinite(opt.min_return), "demos: --min-return must be finite, got {}",
          opt.min_return);
  require(opt.subsample >= 1, "demos: --subsample must be >= 1, got {}", opt.subsample);
  require(opt.subsample_offset >= 0 && opt.subsample_offset < opt.subsample,
          "demos: --subsample-offset must be in [0, --subsample = {}), got {}", opt.subsample,
          opt.subsample_offset);
  const std::vector<int> sizes = parse_sizes(opt.episodes);
  const int largest = *std::max_element(sizes.begin(), sizes.end());
  require(!filter || largest <= std::numeric_limits<int>::max() / kMinReturnAttemptsPerEpisode,
          "demos: --episodes {} is too many for --min-return", largest);
  std::unique_ptr<Env> env = make_env(opt.env_id);
  std::shared_ptr<const Policy> policy;
  RolloutSettings rs;
  PolicyInput input = PolicyInput::kObservation;
  std::string policy_name = "greedy";
  if (!opt.model.empty()) {
    auto q = load_expert(opt.model, env->spec());
    if (softmax) {
      // softmax(Q/τ) needs Q-values: a Double DQN expert's network, not e.g. a TRPO policy.
      auto qnet = std::dynamic_pointer_cast<const rl::QPolicy>(q);
      require(qnet != nullptr,
              "demos: --policy softmax samples softmax(Q/tau) from a Q-network; {} is a {} policy",
              opt.model, q->name());
      policy = std::make_shared<rl::SoftmaxQPolicy>(qnet, opt.tau);
      rs.stochastic = true;
      rs.action_seed = opt.seed + rl::kSoftmaxActionSeedOffset;
      policy_name = "softmax";
    } else {
      policy = q;
    }
  } else if (opt.policy == "expert") {
    require(il::is_hypercube_env(opt.env_id),
            "demos: --policy expert is HypercubeNav's hand-crafted expert; {} has none",
            opt.env_id);
    // The hand-crafted expert of the navigation task, which acts on the true state.
    policy = il::hypercube_expert_policy(opt.env_id);
    input = PolicyInput::kState;
    policy_name = "expert";
  } else {
    require(opt.policy == "clinician",
            "demos: --policy: unknown policy '{}' (known: clinician, expert, softmax)", opt.policy);
    require(opt.env_id == "Sepsis-Sim-v2",
            "demos: --policy clinician is Sepsis-Sim-v2's behaviour policy; {} has none",
            opt.env_id);
    // Oberst & Sontag's physician: ε-soft around the full-information optimum, acting on the
    // full state (diabetes included) and sampling its actions.
    policy = make_sepsis_clinician();
    input = PolicyInput::kState;
    rs.stochastic = true;
    rs.action_seed = opt.seed + kSepsisClinicianActionSeedOffset;  // eval/sepsis.h
    policy_name = "clinician";
  }
  // Episode k always starts from reset(seed + k), so the size-n set is the first n episodes of
  // the largest one: collect once. With --min-return, the first n episodes that qualify.
  rs.episodes = largest;
  rs.seed = opt.seed;
  FilteredEpisodes collected;
  if (filter) {
    const int attempts = kMinReturnAttemptsPerEpisode * largest;
    collected = collect_episodes_with_return(*env, *policy, rs, opt.min_return, attempts, input);
    require(collected.data.num_episodes() == largest,
            "demos: --min-return {}: only {} of {} episodes (reset seeds {}..{}) had a return >= "
            "{}; {} were requested",
            opt.min_return, collected.data.num_episodes(), collected.attempts, opt.seed,
            opt.seed + static_cast<uint64_t>(collected.attempts) - 1, opt.min_return, largest);
  } else {
    collected.data = collect_episodes(*env, *policy, rs, input);
    collected.attempts = largest;
    for (int k = 0; k < largest; ++k) collected.reset_seeds.push_back(opt.seed + k);
  }
  const Dataset& all = collected.data;
  const std::filesystem::path dir(opt.out);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  require(!ec && std::filesystem::is_directory(dir), "{}: cannot create output directory: {}",
          opt.out, ec.message());
  nlohmann::json files = nlohmann::json::array();
  for (int n : sizes) {
    const Dataset whole = all.first_n_episodes(n);
    // Returns are of the whole episodes: a subsampled file holds only the kept steps' rewards.
    const double mean_return = summarize_returns(whole.episode_returns(), {}).mean;
    const Dataset kept = subsample_episodes(whole, opt.subsample, opt.subsample_offset);
    const Dataset d = opt.no_next_obs ? without_next_observations(kept) : kept;
    const std::filesystem::path path = dir / fmt::format("{}-{}.h5", opt.env_id, n);
    save_dataset(path, d);
    files.push_back({{"file", path.filename().string()},
                     {"episodes", n},
                     {"transitions", d.num_transitions()},
                     {"steps", whole.num_transitions()},
                     {"mean_return", mean_return}});
    if (opt.subsample > 1) {
      fmt::print("{}: {} episodes, {} transitions (every {}-th of {} steps), mean return {:.2f}\n",
                 path.string(), n, d.num_transitions(), opt.subsample, whole.num_transitions(),
                 mean_return);
    } else {
      fmt::print("{}: {} episodes, {} transitions, mean return {:.2f}\n", path.string(), n,
                 d.num_transitions(), mean_return);
    }
  }
  // What made the files, for whoever reads them later (the datasets hold no settings).
  nlohmann::json record = {
      {"env", opt.env_id},
      {"policy", policy_name},
      {"model", opt.model.empty() ? nlohmann::json(nullptr) : nlohmann::json(opt.model)},
      {"tau", softmax ? nlohmann::json(opt.tau) : nlohmann::json(nullptr)},
      {"seed", opt.seed},
      {"action_seed", rs.action_seed ? nlohmann::json(*rs.action_seed) : nlohmann::json(nullptr)},
      {"min_return", filter ? nlohmann::json(opt.min_return) : nlohmann::json(nullptr)},
      {"episodes_run", collected.attempts},
      {"reset_seeds", collected.reset_seeds},
      {"subsample", opt.subsample},
      {"subsample_offset", opt.subsample_offset},
      {"next_observations", !opt.no_next_obs},
      {"files", files},
  };
  write_text_atomically(dir / "demos.json", record.dump(2) + "\n");
}

}  // namespace

void add_expert_commands(CLI::App& app) {
  CLI::App* expert =
      app.add_subcommand("expert", "Train and evaluate experts (Double DQN; TRPO for Box actions)");
  expert->require_subcommand(1);

  auto t = std::make_shared<TrainOptions>();
  CLI::App* train = expert->add_subcommand(
      "train", "Train an expert by online Double DQN (TRPO for Box actions)");
  train->add_option("--env", t->env_id, "Gymnasium id, e.g. CartPole-v0")->required();
  train->add_option("--out", t->out, "output directory (model.h5, summary.json, config.toml)")
      ->required();
  train->add_option("--seed", t->seed, "seed of the network, replay and exploration")
      ->check(kSeedCheck);
  train->add_option("--max-steps", t->max_steps,
                    "environment steps (default: the env's preset; TRPO: rounded up to whole "
                    "batches)");
  train->add_option("--config", t->config,
                    "TOML file of DQN (or TRPO: rl/trpo.h keys) settings over the env's preset");
  train
      ->add_option("--algo", t->algo,
                   "dqn (online Double DQN), trpo (TRPO, Gaussian for Box actions) or auto: "
                   "trpo for Box actions, else dqn")
      ->check(CLI::IsMember({"auto", "dqn", "trpo"}));
  train->add_option("--eval-seed", t->eval_seed, "final 100-episode evaluation: reset(seed + k)");
  train->add_flag("--resume", t->resume, "continue from OUT/checkpoint.h5");
  train->add_flag("--quiet", t->quiet, "no progress line");
  train->callback([t] { run_train(*t); });

  auto e = std::make_shared<EvalOptions>();
  CLI::App* eval = expert->add_subcommand("eval", "Greedy returns of a model in its environment");
  eval->add_option("--env", e->env_id, "Gymnasium id")->required();
  eval->add_option("--model", e->model, "model file (nn/model_io HDF5)")->required();
  eval->add_option("--episodes", e->episodes, "episodes (reset(seed + k))");
  eval->add_option("--seed", e->seed, "seed of the first episode")->check(kSeedCheck);
  eval->add_flag("--json", e->json, "print one JSON object");
  eval->callback([e] { run_eval(*e); });
}

void add_demos_command(CLI::App& app) {
  auto d = std::make_shared<DemosOptions>();
  CLI::App* demos = app.add_subcommand("demos", "Record expert or clinician demonstrations");
  demos->add_option("--env", d->env_id, "Gymnasium id")->required();
  demos->add_option("--model", d->model,
                    "expert Q-network model file (greedy, or sampled with --policy softmax)");
  demos->add_option("--policy", d->policy,
                    "softmax: sample a ~ softmax(Q/tau) from --model; "
                    "clinician: Sepsis-Sim-v2's behaviour policy (samples; sees diabetes); "
                    "expert: HypercubeNav's hand-crafted expert (sees the state)");
  d->tau_opt = demos->add_option("--tau", d->tau, "temperature of --policy softmax (> 0)");
  d->min_return_opt = demos->add_option(
      "--min-return", d->min_return,
      "keep only episodes with return >= R, running further start seeds (at most 20x the count)");
  demos->add_option("--subsample", d->subsample,
                    "keep steps t = 0, K, 2K, ... of each episode (the original t is recorded)");
  demos->add_option("--subsample-offset", d->subsample_offset,
                    "with --subsample K: keep t = O, O + K, O + 2K, ... instead (0 <= O < K)");
  demos->add_flag("--no-next-obs", d->no_next_obs,
                  "write (s, a)-only datasets (no s'), as EDM's protocol keeps; only bc, edm and "
                  "random run on them");
  demos->add_option("--episodes", d->episodes, "comma-separated dataset sizes, e.g. 1,10,100");
  demos->add_option("--seed", d->seed, "episode k starts from reset(seed + k)")->check(kSeedCheck);
  demos->add_option("--out", d->out, "output directory (one <env>-<n>.h5 per size)")->required();
  demos->callback([d] { run_demos(*d); });
}

}  // namespace batchirl::cli
