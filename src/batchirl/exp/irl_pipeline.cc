#include "batchirl/exp/irl_pipeline.h"

#include <fmt/format.h>

#include <chrono>
#include <fstream>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/split.h"
#include "batchirl/eval/action_match.h"
#include "batchirl/nn/model_io.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* expert_mu_name(irl::ExpertMuMode m) {
  return m == irl::ExpertMuMode::kEmpirical ? "empirical" : "empirical_bootstrapped";
}

irl::ExpertMuMode parse_expert_mu(const std::string& name) {
  if (name == "empirical") return irl::ExpertMuMode::kEmpirical;
  if (name == "empirical_bootstrapped") return irl::ExpertMuMode::kEmpiricalBootstrapped;
  fail("expert_mu: unknown value '{}' (expected empirical or empirical_bootstrapped)", name);
}

json adam_to_json(const nn::AdamSettings& a) {
  return {{"lr", a.lr},
          {"beta1", a.beta1},
          {"beta2", a.beta2},
          {"eps", a.eps},
          {"tf_epsilon", a.tf_epsilon}};
}

json dsfn_to_json(const irl::DsfnSettings& s) {
  return {{"hidden", s.hidden},
          {"head_gain", s.head_gain},
          {"adam", adam_to_json(s.adam)},
          {"batch_size", s.batch_size},
          {"gamma", s.gamma},
          {"tau", s.tau},
          {"max_iterations", s.max_iterations},
          {"delta", s.delta},
          {"eval_every", s.eval_every},
          {"scale_by_one_minus_gamma", s.scale_by_one_minus_gamma},
          {"grad_clip", s.grad_clip},
          {"seed", s.seed}};
}

// Reads `key` of object j into out, naming where.key on a type error.
template <typename T>
void read_field(const json& j, const char* key, T& out, const std::string& where) {
  if (!j.contains(key)) return;
  try {
    out = j.at(key).get<T>();
  } catch (const json::exception&) {
    fail("{}.{}: wrong type ({})", where, key, j.at(key).dump());
  }
}

void check_known_keys(const json& j, std::initializer_list<const char*> known,
                      const std::string& where) {
  require(j.is_object(), "{}: must be a table", where);
  for (const auto& [key, value] : j.items()) {
    bool ok = false;
    for (const char* k : known) ok = ok || key == k;
    require(ok, "{}: unknown key '{}'", where, key);
  }
}

irl::DsfnSettings dsfn_from_json(const json& j, const std::string& where) {
  irl::DsfnSettings s;
  check_known_keys(j,
                   {"hidden", "head_gain", "adam", "batch_size", "gamma", "tau", "max_iterations",
                    "delta", "eval_every", "scale_by_one_minus_gamma", "grad_clip", "seed"},
                   where);
  read_field(j, "hidden", s.hidden, where);
  read_field(j, "head_gain", s.head_gain, where);
  if (j.contains("adam")) {
    const json& a = j.at("adam");
    const std::string w = where + ".adam";
    check_known_keys(a, {"lr", "beta1", "beta2", "eps", "tf_epsilon"}, w);
    read_field(a, "lr", s.adam.lr, w);
    read_field(a, "beta1", s.adam.beta1, w);
    read_field(a, "beta2", s.adam.beta2, w);
    read_field(a, "eps", s.adam.eps, w);
    read_field(a, "tf_epsilon", s.adam.tf_epsilon, w);
  }
  read_field(j, "batch_size", s.batch_size, where);
  read_field(j, "gamma", s.gamma, where);
  read_field(j, "tau", s.tau, where);
  read_field(j, "max_iterations", s.max_iterations, where);
  read_field(j, "delta", s.delta, where);
  read_field(j, "eval_every", s.eval_every, where);
  read_field(j, "scale_by_one_minus_gamma", s.scale_by_one_minus_gamma, where);
  read_field(j, "grad_clip", s.grad_clip, where);
  read_field(j, "seed", s.seed, where);
  return s;
}

json al_to_json(const BatchAlSettings& s) {
  return {{"max_iterations", s.max_iterations},
          {"margin_tolerance", s.margin_tolerance},
          {"accuracy_drop", s.accuracy_drop},
          {"max_margin", to_string(s.method)},
          {"final_policy", to_string(s.final_policy)}};
}

BatchAlSettings al_from_json(const json& j, const std::string& where) {
  BatchAlSettings s;
  check_known_keys(
      j, {"max_iterations", "margin_tolerance", "accuracy_drop", "max_margin", "final_policy"},
      where);
  read_field(j, "max_iterations", s.max_iterations, where);
  read_field(j, "margin_tolerance", s.margin_tolerance, where);
  read_field(j, "accuracy_drop", s.accuracy_drop, where);
  std::string name;
  if (j.contains("max_margin")) {
    read_field(j, "max_margin", name, where);
    s.method = parse_max_margin_method(name);
  }
  if (j.contains("final_policy")) {
    read_field(j, "final_policy", name, where);
    s.final_policy = parse_final_policy(name);
  }
  return s;
}

// Appends one line to the run's log and, unless quiet, to stderr.
class RunLog {
 public:
  RunLog(const fs::path& path, bool quiet) : out_(path, std::ios::app), quiet_(quiet) {}
  template <typename... Args>
  void operator()(fmt::format_string<Args...> format, Args&&... args) {
    std::string line = fmt::format(format, std::forward<Args>(args)...);
    out_ << line << "\n";
    out_.flush();
    if (!quiet_) fmt::print(stderr, "{}\n", line);
  }

 private:
  std::ofstream out_;
  bool quiet_;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

json vector_json(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

}  // namespace

const char* to_string(IrlMethod m) {
  switch (m) {
    case IrlMethod::kTrilDsfn:
      return "tril+dsfn";
    case IrlMethod::kTril:
      return "tril";
    case IrlMethod::kBc:
      return "bc";
  }
  return "?";
}

IrlMethod parse_irl_method(const std::string& name) {
  for (IrlMethod m : {IrlMethod::kTrilDsfn, IrlMethod::kTril, IrlMethod::kBc}) {
    if (name == to_string(m)) return m;
  }
  fail("method: unknown method '{}' (expected tril+dsfn, tril or bc)", name);
}

rl::DqnSettings IrlConfig::default_offline_dqn() {
  rl::DqnSettings s;
  s.quiet = true;
  // Support constraint on TRIL's π0 (discrete BCQ's threshold 0.3): see DqnSettings::bcq_threshold.
  s.bcq_threshold = 0.3;
  return s;
}

json to_json(const IrlConfig& c) {
  return {{"method", to_string(c.method)},
          {"seed", c.seed},
          {"train_fraction", c.train_fraction},
          {"features", il::feature_mode_name(c.features)},
          {"expert_mu", expert_mu_name(c.expert_mu)},
          {"quiet", c.quiet},
          {"tril", il::to_json(c.tril)},
          {"dsfn", dsfn_to_json(c.dsfn)},
          {"dqn", rl::to_json(c.dqn)},
          {"al", al_to_json(c.al)}};
}

IrlConfig irl_config_from_json(const json& j, const std::string& where) {
  IrlConfig c;
  check_known_keys(j,
                   {"method", "seed", "train_fraction", "features", "expert_mu", "quiet", "tril",
                    "dsfn", "dqn", "al"},
                   where);
  std::string name;
  if (j.contains("method")) {
    read_field(j, "method", name, where);
    c.method = parse_irl_method(name);
  }
  read_field(j, "seed", c.seed, where);
  read_field(j, "train_fraction", c.train_fraction, where);
  if (j.contains("features")) {
    read_field(j, "features", name, where);
    c.features = il::parse_feature_mode(name);
  }
  if (j.contains("expert_mu")) {
    read_field(j, "expert_mu", name, where);
    c.expert_mu = parse_expert_mu(name);
  }
  read_field(j, "quiet", c.quiet, where);
  if (j.contains("tril")) c.tril = il::tril_settings_from_json(j.at("tril"), where + ".tril");
  if (j.contains("dsfn")) c.dsfn = dsfn_from_json(j.at("dsfn"), where + ".dsfn");
  if (j.contains("dqn")) c.dqn = rl::dqn_settings_from_json(j.at("dqn"), c.dqn, where + ".dqn");
  if (j.contains("al")) c.al = al_from_json(j.at("al"), where + ".al");
  require(c.train_fraction > 0 && c.train_fraction < 1,
          "{}.train_fraction: must be in (0, 1), got {}", where, c.train_fraction);
  require(c.tril.lambda >= 0, "{}.tril.lambda: must be >= 0, got {}", where, c.tril.lambda);
  return c;
}

IrlConfig load_irl_config(const fs::path& toml_path) {
  return irl_config_from_json(load_toml_as_json(toml_path), toml_path.string());
}

IrlRunSummary run_irl(const Dataset& data, const std::string& data_path, const IrlConfig& config,
                      const fs::path& out_dir) {
  const auto t0 = std::chrono::steady_clock::now();
  require(data.num_transitions() > 0, "{}: the dataset is empty", data_path);
  require(data.action_kind == ActionKind::kDiscrete,
          "{}: batch IRL needs discrete actions, the dataset has continuous ones", data_path);
  require(config.tril.lambda >= 0, "tril.lambda: must be >= 0, got {}", config.tril.lambda);

  // Stage settings, with seeds derived from the run's seed so one number reproduces the run.
  il::TrilSettings tril = config.tril;
  tril.seed = config.seed;
  tril.train_fraction = config.train_fraction;
  tril.quiet = config.quiet;
  if (config.method == IrlMethod::kBc) tril.lambda = 0.0;
  il::validate(tril);
  rl::DqnSettings dqn = config.dqn;
  dqn.validate();

  fs::create_directories(out_dir / "policies");
  RunLog log(out_dir / "log.txt", config.quiet);
  IrlConfig as_run = config;
  as_run.tril = tril;
  write_text_atomically(out_dir / "config.toml",
                        fmt::format("# batchirl irl: configuration as run\n# data = {}\n{}",
                                    data_path, json_to_toml(to_json(as_run))));
  log("batchirl irl: method {} on {} ({} episodes, {} transitions), seed {}",
      to_string(config.method), data_path, data.num_episodes(), data.num_transitions(),
      config.seed);

  const Split split = split_episodes(data, {config.train_fraction, config.seed});
  log("split: {} train / {} validation episodes{}", split.train.num_episodes(),
      split.validation.num_episodes(), split.overlapping ? " (one episode: overlapping)" : "");

  // Stage 1: TRIL (or BC) gives π0 and φ.
  il::TrilModel model =
      config.method == IrlMethod::kBc ? il::train_bc(data, tril) : il::train_tril(data, tril);
  il::save_tril(out_dir / "tril.h5", model);
  auto pi0 = std::make_shared<il::TrilPolicy>(model);
  log("{}: {} iterations (best at {}), validation loss {:.4f}, {:.1f}s", pi0->name(),
      model.history.iterations_run, model.history.best_iteration, model.history.best_val_loss,
      seconds_since(t0));

  json result = {{"method", to_string(config.method)},
                 {"env_id", data.env_id},
                 {"data", data_path},
                 {"seed", config.seed},
                 {"validation_episodes", split.validation_episodes}};
  IrlRunSummary summary;
  summary.method = to_string(config.method);
  std::shared_ptr<const Policy> final_policy = pi0;

  if (config.method != IrlMethod::kTrilDsfn) {
    summary.stop_reason = "n/a";
    result["final_policy"] = {{"kind", "file"}, {"path", "tril.h5"}};
  } else {
    // Stage 2: features, μ_E, and the batch apprenticeship-learning loop.
    il::TrilFeatures phi(model, config.features);
    irl::DsfnSettings dsfn = config.dsfn;
    dsfn.quiet = config.quiet;
    irl::DsfnEstimator estimator(split.train, split.validation, phi, dsfn);

    // φ of every transition of both splits, computed once: the DQN reward is wᵀφ.
    RowMatrixD phi_train, phi_val;
    phi.features(split.train.observations, split.train.actions, phi_train);
    phi.features(split.validation.observations, split.validation.actions, phi_val);

    // Feature expectations enter the max-margin step as (1−γ)·μ: with φ ∈ [0,1]^d that lies in
    // [0,1]^d too, so the thesis's margin 0.1 ("φ, w normalised, bounded") keeps its meaning.
    const double scale = 1.0 - dsfn.gamma;
    // μ^{π0} first: the bootstrapped μ_E needs a DSFN model of a near-expert policy.
    Eigen::VectorXd mu0 = scale * estimator.estimate(*pi0);
    irl::DsfnModel model0 = estimator.last_model();
    irl::ExpertMuSettings mu_settings{dsfn.gamma, config.expert_mu};
    Eigen::VectorXd mu_expert =
        scale * irl::expert_feature_expectations(data, phi, mu_settings, &model0, pi0.get());
    log("mu_E ({}): |mu_E| = {:.4f}; |mu_E - mu_0| = {:.4f}", expert_mu_name(config.expert_mu),
        mu_expert.norm(), (mu_expert - mu0).norm());

    std::vector<std::string> policy_files{"tril.h5"};
    std::vector<int64_t> dqn_iterations{0};
    BatchAlStages stages;
    stages.validation_accuracy = [&](const Policy& p) {
      return top_k_match(p, split.validation, 1);
    };
    stages.estimate_mu = [&](const Policy& p, int i) {
      if (i == 0) return mu0;
      dsfn.seed = config.dsfn.seed + 1000003ULL * static_cast<uint64_t>(i);
      irl::DsfnEstimator e(split.train, split.validation, phi, dsfn);
      return Eigen::VectorXd(scale * e.estimate(p));
    };
    stages.solve_mdp = [&](const Eigen::VectorXd& w, int i) -> std::shared_ptr<const Policy> {
      rl::RewardFn reward = [&](const Dataset& d, std::span<const int64_t> idx,
                                std::span<double> out) {
        const RowMatrixD& phis = &d == &split.train ? phi_train : phi_val;
        require(&d == &split.train || &d == &split.validation,
                "irl: the DQN asked for rewards of an unknown dataset");
        for (std::size_t k = 0; k < idx.size(); ++k) out[k] = phis.row(idx[k]).dot(w);
      };
      rl::DqnSettings s = dqn;
      s.seed = config.dqn.seed + 7919ULL * static_cast<uint64_t>(i) + config.seed;
      rl::OfflineResult r = rl::train_offline(split.train, split.validation, reward, s, pi0);
      std::string file = fmt::format("policies/pi_{}.h5", i);
      json meta = {{"kind", "dqn"}, {"iteration", i}};
      if (s.bcq_threshold > 0) {
        meta["behavior"] = "../tril.h5";  // relative to the policy file
        meta["bcq_threshold"] = s.bcq_threshold;
      }
      r.policy->save(out_dir / file, meta.dump());
      policy_files.push_back(file);
      dqn_iterations.push_back(r.iterations);
      log("iteration {}: offline DQN {} iterations, validation TD loss {:.4g}{}", i, r.iterations,
          r.final_val_loss, r.converged ? " (converged)" : "");
      return r.acting;
    };
    std::vector<json> history;

    BatchAlResult al = run_batch_al(mu_expert, pi0, stages, config.al);
    for (const BatchAlIteration& row : al.history) {
      log("pi_{}: validation top-1 {:.4f}, margin {:.4f}", row.iteration, row.validation_top1,
          row.margin);
      history.push_back({{"iteration", row.iteration},
                         {"policy", policy_files[row.iteration]},
                         {"validation_top1", row.validation_top1},
                         {"margin", row.margin},
                         {"dqn_iterations", dqn_iterations[row.iteration]},
                         {"mu", vector_json(row.mu)},
                         {"w", vector_json(row.w)}});
    }
    summary.stop_reason = al.stop_reason;
    summary.chosen = al.chosen;
    summary.iterations = static_cast<int>(al.policies.size()) - 1;
    final_policy = al.final_policy;
    if (al.chosen >= 0) {
      result["final_policy"] = {{"kind", "file"}, {"path", policy_files[al.chosen]}};
    } else {
      result["final_policy"] = {
          {"kind", "mixture"}, {"paths", policy_files}, {"weights", vector_json(al.mixture)}};
    }
    result["stop_reason"] = al.stop_reason;
    result["chosen"] = al.chosen;
    result["mu_expert"] = vector_json(mu_expert);
    result["history"] = history;
    write_text_atomically(out_dir / "reward_weights.json",
                          json{{"features", il::feature_mode_name(config.features)},
                               {"dim", phi.dim()},
                               {"w", vector_json(al.w)},
                               {"mixture", vector_json(al.mixture)}}
                              .dump(2));
    std::string csv = "iteration,policy,validation_top1,margin,dqn_iterations\n";
    for (const auto& h : history) {
      csv += fmt::format("{},{},{},{},{}\n", h["iteration"].get<int>(),
                         h["policy"].get<std::string>(), h["validation_top1"].get<double>(),
                         h["margin"].get<double>(), h["dqn_iterations"].get<int64_t>());
    }
    write_text_atomically(out_dir / "history.csv", csv);
  }

  summary.validation_top1 = top_k_match(*final_policy, split.validation, 1);
  summary.validation_top3 = top_k_match(*final_policy, split.validation, 3);
  summary.seconds = seconds_since(t0);
  result["validation_top1"] = summary.validation_top1;
  result["validation_top3"] = summary.validation_top3;
  result["seconds"] = summary.seconds;
  // result.json last: its presence marks a finished run.
  write_text_atomically(out_dir / "result.json", result.dump(2));
  log("done in {:.1f}s: final policy top-1 {:.4f}, top-3 {:.4f} on validation", summary.seconds,
      summary.validation_top1, summary.validation_top3);
  return summary;
}

std::shared_ptr<const Policy> load_policy_file(const fs::path& path) {
  nn::LoadedModel<float> loaded = nn::load_model<float>(path);
  std::string kind;
  json meta;
  try {
    meta = json::parse(loaded.extras.metadata);
    if (meta.is_object()) kind = meta.value("kind", "");
  } catch (const json::exception&) {
  }
  if (kind == "tril") return std::make_shared<il::TrilPolicy>(il::load_tril(path));
  if (kind == "dqn" && meta.contains("behavior")) {
    // An offline-DQN policy restricted to its behaviour model's support.
    require(meta["behavior"].is_string() && meta.value("bcq_threshold", 0.0) > 0,
            "{}: metadata: behavior / bcq_threshold malformed", path.string());
    auto behavior = load_policy_file(path.parent_path() / meta["behavior"].get<std::string>());
    return std::make_shared<rl::SupportConstrainedPolicy>(rl::QPolicy::load(path), behavior,
                                                          meta.value("bcq_threshold", 0.0));
  }
  // Q-networks (experts, IRL policies) carry kind "dqn" or no kind at all.
  return rl::QPolicy::load(path);
}

std::shared_ptr<const Policy> load_run_policy(const fs::path& run_dir) {
  const fs::path result_path = run_dir / "result.json";
  require(fs::exists(result_path), "{}: no result.json (not a finished batchirl irl run)",
          run_dir.string());
  json result;
  try {
    result = json::parse(read_text_file(result_path));
  } catch (const json::exception& e) {
    fail("{}: not valid JSON: {}", result_path.string(), e.what());
  }
  require(result.contains("final_policy") && result["final_policy"].is_object(),
          "{}: final_policy: missing", result_path.string());
  const json& fp = result["final_policy"];
  const std::string kind = fp.value("kind", "");
  if (kind == "file") return load_policy_file(run_dir / fp.value("path", ""));
  require(kind == "mixture", "{}: final_policy.kind: unknown '{}'", result_path.string(), kind);
  std::vector<std::shared_ptr<const Policy>> components;
  for (const auto& p : fp.at("paths"))
    components.push_back(load_policy_file(run_dir / p.get<std::string>()));
  return std::make_shared<MixturePolicy>(components, fp.at("weights").get<std::vector<double>>());
}

}  // namespace batchirl
