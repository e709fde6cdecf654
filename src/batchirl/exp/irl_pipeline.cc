#include "batchirl/exp/irl_pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <functional>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/settings.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/split.h"
#include "batchirl/eval/action_match.h"
#include "batchirl/irl/basis_feature_map.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/rl/offline_dqn.h"
#include "batchirl/rl/q_policy.h"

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

json lstd_to_json(const irl::LstdMuSettings& s) {
  return {{"gamma", s.gamma},
          {"ridge", s.ridge},
          {"rank_tolerance", s.rank_tolerance},
          {"chunk_rows", s.chunk_rows}};
}

irl::LstdMuSettings lstd_from_json(const json& j, const std::string& where) {
  irl::LstdMuSettings s;
  check_known_keys(j, {"gamma", "ridge", "rank_tolerance", "chunk_rows"}, where);
  read_field(j, "gamma", s.gamma, where);
  read_field(j, "ridge", s.ridge, where);
  read_field(j, "rank_tolerance", s.rank_tolerance, where);
  read_field(j, "chunk_rows", s.chunk_rows, where);
  require(s.gamma >= 0 && s.gamma < 1, "{}.gamma: must be in [0, 1), got {}", where, s.gamma);
  require(s.ridge >= 0, "{}.ridge: must be >= 0, got {}", where, s.ridge);
  require(s.rank_tolerance > 0 && s.rank_tolerance < 1, "{}.rank_tolerance: must be in (0, 1)",
          where);
  require(s.chunk_rows >= 1, "{}.chunk_rows: must be >= 1", where);
  return s;
}

json scirl_to_json(const irl::ScirlSettings& s) {
  return {{"non_expert_mu", irl::to_string(s.non_expert)},
          {"margin", s.margin},
          {"iterations", s.iterations},
          {"step", s.step},
          {"l2", s.l2},
          {"max_samples", s.max_samples}};
}

irl::ScirlSettings scirl_from_json(const json& j, const std::string& where) {
  irl::ScirlSettings s;
  check_known_keys(j, {"non_expert_mu", "margin", "iterations", "step", "l2", "max_samples"},
                   where);
  if (j.contains("non_expert_mu")) {
    std::string name;
    read_field(j, "non_expert_mu", name, where);
    s.non_expert = irl::parse_scirl_non_expert_mu(name);
  }
  read_field(j, "margin", s.margin, where);
  read_field(j, "iterations", s.iterations, where);
  read_field(j, "step", s.step, where);
  read_field(j, "l2", s.l2, where);
  read_field(j, "max_samples", s.max_samples, where);
  try {
    irl::validate(s);
  } catch (const Error& e) {
    fail("{}: {}", where, e.what());
  }
  return s;
}

json baseline_to_json(const BaselineConfig& b) {
  return {{"features", b.features},
          {"pi0", b.pi0},
          {"lstd", lstd_to_json(b.lstd)},
          {"scirl", scirl_to_json(b.scirl)}};
}

BaselineConfig baseline_from_json(const json& j, const std::string& where) {
  BaselineConfig b;
  check_known_keys(j, {"features", "pi0", "lstd", "scirl"}, where);
  read_field(j, "features", b.features, where);
  read_field(j, "pi0", b.pi0, where);
  require(b.features == "basis" || b.features == "tril",
          "{}.features: unknown value '{}' (expected basis or tril)", where, b.features);
  require(b.pi0 == "bc" || b.pi0 == "tril", "{}.pi0: unknown value '{}' (expected bc or tril)",
          where, b.pi0);
  if (j.contains("lstd")) b.lstd = lstd_from_json(j.at("lstd"), where + ".lstd");
  if (j.contains("scirl")) b.scirl = scirl_from_json(j.at("scirl"), where + ".scirl");
  return b;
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
    case IrlMethod::kLstdMu:
      return "lstd-mu";
    case IrlMethod::kScirl:
      return "scirl";
    case IrlMethod::kRandom:
      return "random";
  }
  return "?";
}

IrlMethod parse_irl_method(const std::string& name) {
  for (IrlMethod m : {IrlMethod::kTrilDsfn, IrlMethod::kTril, IrlMethod::kBc, IrlMethod::kLstdMu,
                      IrlMethod::kScirl, IrlMethod::kRandom}) {
    if (name == to_string(m)) return m;
  }
  fail("method: unknown method '{}' (expected tril+dsfn, tril, bc, lstd-mu, scirl or random)",
       name);
}

rl::OfflineDqnSettings IrlConfig::default_offline_dqn() {
  rl::OfflineDqnSettings s;
  s.quiet = true;
  // Support constraint on TRIL's π0 (discrete BCQ's threshold 0.3): see
  // OfflineDqnSettings::bcq_threshold.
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
          {"dqn", settings_to_json(c.dqn)},
          {"al", al_to_json(c.al)},
          {"baseline", baseline_to_json(c.baseline)}};
}

IrlConfig irl_config_from_json(const json& j, const std::string& where) {
  IrlConfig c;
  check_known_keys(j,
                   {"method", "seed", "train_fraction", "features", "expert_mu", "quiet", "tril",
                    "dsfn", "dqn", "al", "baseline"},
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
  if (j.contains("dqn")) c.dqn = settings_from_json(j.at("dqn"), where + ".dqn", c.dqn);
  if (j.contains("al")) c.al = al_from_json(j.at("al"), where + ".al");
  if (j.contains("baseline"))
    c.baseline = baseline_from_json(j.at("baseline"), where + ".baseline");
  require(c.train_fraction > 0 && c.train_fraction < 1,
          "{}.train_fraction: must be in (0, 1), got {}", where, c.train_fraction);
  require(c.tril.lambda >= 0, "{}.tril.lambda: must be >= 0, got {}", where, c.tril.lambda);
  return c;
}

IrlConfig load_irl_config(const fs::path& toml_path) {
  return irl_config_from_json(load_toml_as_json(toml_path), toml_path.string());
}

namespace {

// r(s,a) = wᵀφ(s,a) over the two splits, for the offline DQN: from φ precomputed for every
// transition (TRIL's φ, as before), or computed chunk by chunk (the baselines' bases, whose
// N × d matrices get large at 1000 episodes; each row is computed independently, so chunking
// changes no value).
rl::RewardFn linear_reward(const FeatureMap& phi, const Eigen::VectorXd& w, const Split& split,
                           const RowMatrixD* phi_train, const RowMatrixD* phi_val) {
  return [&phi, w, &split, phi_train, phi_val](const Dataset& d, std::span<const int64_t> idx,
                                               std::span<double> out) {
    require(&d == &split.train || &d == &split.validation,
            "irl: the DQN asked for rewards of an unknown dataset");
    const RowMatrixD* pre = &d == &split.train ? phi_train : phi_val;
    if (pre != nullptr) {
      for (std::size_t k = 0; k < idx.size(); ++k) out[k] = pre->row(idx[k]).dot(w);
      return;
    }
    constexpr std::size_t kChunk = 4096;
    RowMatrixF obs;
    std::vector<int32_t> act;
    RowMatrixD f;
    for (std::size_t b = 0; b < idx.size(); b += kChunk) {
      const std::size_t e = std::min(idx.size(), b + kChunk);
      obs.resize(static_cast<Eigen::Index>(e - b), d.obs_dim());
      act.resize(e - b);
      for (std::size_t k = b; k < e; ++k) {
        obs.row(static_cast<Eigen::Index>(k - b)) = d.observations.row(idx[k]);
        act[k - b] = d.actions[static_cast<std::size_t>(idx[k])];
      }
      phi.features(obs, act, f);
      const Eigen::VectorXd r = f * w;
      for (std::size_t k = b; k < e; ++k) out[k] = r[static_cast<Eigen::Index>(k - b)];
    }
  };
}

// What the IRL stages of one run share.
struct RunContext {
  const Dataset& data;
  const Split& split;
  const IrlConfig& config;
  const rl::OfflineDqnSettings& dqn;
  const fs::path& out_dir;
  RunLog& log;
  std::shared_ptr<const Policy> pi0;  // also the DQN's behaviour model
  std::string pi0_file;               // relative to out_dir
  bool resume = false;
};

// progress.json: the μ and policy file of every finished IRL iteration, for resume.
json load_progress(const fs::path& out_dir) {
  const fs::path p = out_dir / "progress.json";
  if (!fs::exists(p)) return json{{"mu", json::object()}, {"dqn_iterations", json::object()}};
  try {
    return json::parse(read_text_file(p));
  } catch (const json::exception& e) {
    fail("{}: not valid JSON: {}", p.string(), e.what());
  }
}

struct SolveResult {
  std::shared_ptr<const Policy> acting;
  int64_t iterations = 0;
};

// One offline Double DQN solve on r = wᵀφ, saved to out_dir/file (a policies/ path).
SolveResult solve_and_save(const RunContext& ctx, const rl::RewardFn& reward, uint64_t seed,
                           const std::string& file, json meta) {
  rl::OfflineDqnSettings s = ctx.dqn;
  s.seed = seed;
  rl::OfflineResult r =
      rl::train_offline(ctx.split.train, ctx.split.validation, reward, s, ctx.pi0);
  if (s.bcq_threshold > 0) {
    meta["behavior"] = "../" + ctx.pi0_file;  // relative to the policy file
    meta["bcq_threshold"] = s.bcq_threshold;
  }
  r.policy->save(ctx.out_dir / file, meta.dump());
  ctx.log("{}: offline DQN {} iterations, validation TD loss {:.4g}{}", file, r.iterations,
          r.final_val_loss, r.converged ? " (converged)" : "");
  return {r.acting, r.iterations};
}

// Batch apprenticeship learning (Algorithm 3) with a given μ estimator (already scaled by 1−γ),
// writing history.csv and reward_weights.json and filling result/summary.
void run_al_loop(const RunContext& ctx, const FeatureMap& phi, const RowMatrixD* phi_train,
                 const RowMatrixD* phi_val, const Eigen::VectorXd& mu_expert,
                 const std::function<Eigen::VectorXd(const Policy&, int)>& estimate_mu,
                 json& result, IrlRunSummary& summary,
                 std::shared_ptr<const Policy>& final_policy) {
  const IrlConfig& config = ctx.config;
  std::vector<std::string> policy_files{ctx.pi0_file};
  std::vector<int64_t> dqn_iterations{0};
  json progress = ctx.resume ? load_progress(ctx.out_dir)
                             : json{{"mu", json::object()}, {"dqn_iterations", json::object()}};
  auto save_progress = [&] {
    write_text_atomically(ctx.out_dir / "progress.json", progress.dump());
  };
  BatchAlStages stages;
  stages.validation_accuracy = [&](const Policy& p) {
    return top_k_match(p, ctx.split.validation, 1);
  };
  stages.estimate_mu = [&](const Policy& p, int i) -> Eigen::VectorXd {
    const std::string key = std::to_string(i);
    if (progress["mu"].contains(key)) {
      std::vector<double> mu = progress["mu"][key].get<std::vector<double>>();
      ctx.log("pi_{}: feature expectation reused from progress.json", i);
      return Eigen::Map<const Eigen::VectorXd>(mu.data(), static_cast<Eigen::Index>(mu.size()));
    }
    Eigen::VectorXd mu = estimate_mu(p, i);
    progress["mu"][key] = vector_json(mu);
    save_progress();
    return mu;
  };
  stages.solve_mdp = [&](const Eigen::VectorXd& w, int i) -> std::shared_ptr<const Policy> {
    std::string file = fmt::format("policies/pi_{}.h5", i);
    const std::string key = std::to_string(i);
    if (progress["dqn_iterations"].contains(key) && fs::exists(ctx.out_dir / file)) {
      ctx.log("{}: reused from an earlier run (resume)", file);
      policy_files.push_back(file);
      dqn_iterations.push_back(progress["dqn_iterations"][key].get<int64_t>());
      return load_policy_file(ctx.out_dir / file);
    }
    SolveResult r =
        solve_and_save(ctx, linear_reward(phi, w, ctx.split, phi_train, phi_val),
                       config.dqn.seed + 7919ULL * static_cast<uint64_t>(i) + config.seed, file,
                       json{{"kind", "dqn"}, {"iteration", i}});
    policy_files.push_back(file);
    dqn_iterations.push_back(r.iterations);
    progress["dqn_iterations"][key] = r.iterations;
    save_progress();
    return r.acting;
  };
  std::vector<json> history;
  BatchAlResult al = run_batch_al(mu_expert, ctx.pi0, stages, config.al);
  for (const BatchAlIteration& row : al.history) {
    ctx.log("pi_{}: validation top-1 {:.4f}, margin {:.4f}", row.iteration, row.validation_top1,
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
  write_text_atomically(ctx.out_dir / "reward_weights.json",
                        json{{"features", phi.name()},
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
  write_text_atomically(ctx.out_dir / "history.csv", csv);
}

// The baselines' φ and how a policy file names it again (paths relative to policies/).
struct BaselineFeatures {
  std::shared_ptr<const FeatureMap> phi;
  json file_json;
};

BaselineFeatures baseline_features(const RunContext& ctx, const il::TrilModel* tril_model,
                                   const std::string& tril_file) {
  const IrlConfig& config = ctx.config;
  if (config.baseline.features == "tril") {
    require(tril_model != nullptr, "irl: baseline.features = tril without a TRIL model");
    return {std::make_shared<il::TrilFeatures>(*tril_model, config.features),
            json{{"type", "tril"},
                 {"model", "../" + tril_file},
                 {"mode", il::feature_mode_name(config.features)}}};
  }
  // The basis is fitted on the env's observation box: the env id must be known.
  auto basis = std::make_shared<irl::BasisFeatureMap>(
      irl::basis_recipe_for_env(ctx.data.env_id, config.seed));
  require(basis->obs_dim() == ctx.data.obs_dim() && basis->num_actions() == ctx.data.num_actions,
          "irl: the {} basis ({} obs, {} actions) does not fit the dataset ({} obs, {} actions)",
          ctx.data.env_id, basis->obs_dim(), basis->num_actions(), ctx.data.obs_dim(),
          ctx.data.num_actions);
  json j = {{"type", "basis"}, {"basis", basis->to_json()}};
  return {basis, j};
}

json lstd_info_json(const irl::LstdMuFitInfo& i) {
  return {{"transitions", i.transitions}, {"dim_psi", i.dim_psi},         {"rank", i.rank},
          {"fallback", i.fallback},       {"pivot_ratio", i.pivot_ratio}, {"residual", i.residual}};
}

}  // namespace

IrlRunSummary run_irl(const Dataset& data, const std::string& data_path, const IrlConfig& config,
                      const fs::path& out_dir, bool resume) {
  const auto t0 = std::chrono::steady_clock::now();
  require(data.num_transitions() > 0, "{}: the dataset is empty", data_path);
  require(data.action_kind == ActionKind::kDiscrete,
          "{}: batch IRL needs discrete actions, the dataset has continuous ones", data_path);
  require(config.tril.lambda >= 0, "tril.lambda: must be >= 0, got {}", config.tril.lambda);
  const bool baseline = config.method == IrlMethod::kLstdMu || config.method == IrlMethod::kScirl;
  // Unknown env ids fail here, before any training.
  if (baseline && config.baseline.features == "basis")
    irl::basis_recipe_for_env(data.env_id, config.seed);

  // Stage settings, with seeds derived from the run's seed so one number reproduces the run.
  il::TrilSettings tril = config.tril;
  tril.seed = config.seed;
  tril.train_fraction = config.train_fraction;
  tril.quiet = config.quiet;
  if (config.method == IrlMethod::kBc) tril.lambda = 0.0;
  il::validate(tril);
  rl::OfflineDqnSettings dqn = config.dqn;
  rl::validate(dqn);

  IrlConfig as_run = config;
  as_run.tril = tril;
  if (resume && fs::exists(out_dir / "config.toml")) {
    IrlConfig before = load_irl_config(out_dir / "config.toml");
    before.quiet = as_run.quiet;  // progress output may differ between the runs
    require(to_json(before) == to_json(as_run),
            "{}: resume: the configuration differs from the one recorded there",
            (out_dir / "config.toml").string());
  }
  fs::create_directories(out_dir / "policies");
  RunLog log(out_dir / "log.txt", config.quiet);
  write_text_atomically(out_dir / "config.toml",
                        fmt::format("# batchirl irl: configuration as run\n# data = {}\n{}",
                                    data_path, json_to_toml(to_json(as_run))));
  log("batchirl irl: method {} on {} ({} episodes, {} transitions), seed {}",
      to_string(config.method), data_path, data.num_episodes(), data.num_transitions(),
      config.seed);

  const Split split = split_episodes(data, {config.train_fraction, config.seed});
  log("split: {} train / {} validation episodes{}", split.train.num_episodes(),
      split.validation.num_episodes(), split.overlapping ? " (one episode: overlapping)" : "");

  json result = {{"method", to_string(config.method)},
                 {"env_id", data.env_id},
                 {"data", data_path},
                 {"seed", config.seed},
                 {"validation_episodes", split.validation_episodes}};
  IrlRunSummary summary;
  summary.method = to_string(config.method);
  summary.stop_reason = "n/a";
  std::shared_ptr<const Policy> final_policy;

  if (config.method == IrlMethod::kRandom) {
    // No training: π(a|s) = 1/|A|.
    final_policy = std::make_shared<RandomPolicy>(data.obs_dim(), data.num_actions);
    result["final_policy"] = {
        {"kind", "random"}, {"obs_dim", data.obs_dim()}, {"num_actions", data.num_actions}};
  } else {
    // Stage 1: π0 (TRIL or BC); for the baselines BC unless baseline.pi0 = "tril".
    const bool pi0_bc =
        config.method == IrlMethod::kBc || (baseline && config.baseline.pi0 == "bc");
    const bool reuse_pi0 = resume && fs::exists(out_dir / "tril.h5");
    il::TrilModel model = reuse_pi0 ? il::load_tril(out_dir / "tril.h5")
                          : pi0_bc  ? il::train_bc(data, tril)
                                    : il::train_tril(data, tril);
    if (!reuse_pi0) il::save_tril(out_dir / "tril.h5", model);
    auto pi0 = std::make_shared<il::TrilPolicy>(model);
    log("{}: {} iterations (best at {}), validation loss {:.4f}, {:.1f}s", pi0->name(),
        model.history.iterations_run, model.history.best_iteration, model.history.best_val_loss,
        seconds_since(t0));
    final_policy = pi0;
    result["final_policy"] = {{"kind", "file"}, {"path", "tril.h5"}};
    RunContext ctx{data, split, config, dqn, out_dir, log, pi0, "tril.h5", resume};

    if (config.method == IrlMethod::kTrilDsfn) {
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
      auto estimate = [&](const Policy& p, int i) {
        if (i == 0) return mu0;
        dsfn.seed = config.dsfn.seed + 1000003ULL * static_cast<uint64_t>(i);
        irl::DsfnEstimator e(split.train, split.validation, phi, dsfn);
        return Eigen::VectorXd(scale * e.estimate(p));
      };
      run_al_loop(ctx, phi, &phi_train, &phi_val, mu_expert, estimate, result, summary,
                  final_policy);
    } else if (baseline) {
      // TRIL's φ when asked for: the π0 model itself, or a TRIL model trained beside a BC π0.
      std::unique_ptr<il::TrilModel> tril_phi;
      std::string tril_file = "tril.h5";
      if (config.baseline.features == "tril" && pi0_bc) {
        tril_phi = std::make_unique<il::TrilModel>(il::train_tril(data, tril));
        tril_file = "tril_features.h5";
        il::save_tril(out_dir / tril_file, *tril_phi);
        log("tril (features): {} iterations, {:.1f}s", tril_phi->history.iterations_run,
            seconds_since(t0));
      }
      BaselineFeatures features =
          baseline_features(ctx, tril_phi ? tril_phi.get() : &model, tril_file);
      const FeatureMap& phi = *features.phi;
      log("features: {} ({} dims)", phi.name(), phi.dim());
      result["features"] = phi.name();
      irl::LstdMuSettings lstd = config.baseline.lstd;

      if (config.method == IrlMethod::kLstdMu) {
        irl::LstdMuEstimator estimator(split.train, split.validation, features.phi, nullptr, lstd);
        const double scale = 1.0 - lstd.gamma;  // as for DSFN: (1−γ)μ enters max-margin
        Eigen::VectorXd mu0 = scale * estimator.estimate(*pi0);
        const irl::LstdMuModel model0 = estimator.last_model();
        Eigen::VectorXd mu_expert =
            config.expert_mu == irl::ExpertMuMode::kEmpirical
                ? Eigen::VectorXd(scale *
                                  irl::expert_feature_expectations(
                                      data, phi, {lstd.gamma, irl::ExpertMuMode::kEmpirical}))
                : Eigen::VectorXd(scale *
                                  irl::expert_feature_expectations_lstd(data, phi, model0, *pi0));
        log("lstd-mu of pi0: rank {}/{}{}, pivot ratio {:.3g}, residual {:.3g}", model0.info().rank,
            model0.info().dim_psi, model0.info().fallback ? " (min-norm fallback)" : "",
            model0.info().pivot_ratio, model0.info().residual);
        log("mu_E ({}): |mu_E| = {:.4f}; |mu_E - mu_0| = {:.4f}", expert_mu_name(config.expert_mu),
            mu_expert.norm(), (mu_expert - mu0).norm());
        std::vector<json> fits{lstd_info_json(model0.info())};
        auto estimate = [&](const Policy& p, int i) {
          if (i == 0) return mu0;
          Eigen::VectorXd mu = scale * estimator.estimate(p);
          fits.push_back(lstd_info_json(estimator.last_model().info()));
          return mu;
        };
        run_al_loop(ctx, phi, nullptr, nullptr, mu_expert, estimate, result, summary, final_policy);
        result["lstd_fits"] = fits;
      } else {
        // SCIRL on the train split; π0 stands in for the expert's next action at truncations.
        irl::ScirlSettings ss = config.baseline.scirl;
        ss.lstd = lstd;
        ss.seed = config.seed;
        irl::ScirlResult sc = irl::scirl(split.train, features.phi, nullptr, pi0.get(), ss);
        const irl::ClassifierResult& cl = sc.classifier;
        log("scirl: lstd-mu rank {}/{}{}; classifier J {:.4f} (J(0) = {:.4f}) at iteration {} of "
            "{}; decision rule matches {:.4f} of {} train samples, {:.1f}s",
            sc.expert_mu->info().rank, sc.expert_mu->info().dim_psi,
            sc.expert_mu->info().fallback ? " (min-norm fallback)" : "", cl.objective,
            cl.objectives.front(), cl.best_iteration, cl.iterations_run, sc.train_match, sc.samples,
            sc.seconds);
        const std::string classifier_file = "policies/scirl_classifier.json";
        write_text_atomically(out_dir / classifier_file,
                              json{{"kind", "linear_score"},
                                   {"name", "scirl"},
                                   {"features", features.file_json},
                                   {"v", vector_json(sc.policy->weights())}}
                                  .dump(2));
        // The MDP solver on r = wᵀφ, w scaled to unit norm (the classifier's scale is arbitrary;
        // the max-margin loop's w is unit-norm too, so the DQN sees rewards of the same size).
        const double wn = sc.w.norm();
        const Eigen::VectorXd w_unit = wn > 0 ? Eigen::VectorXd(sc.w / wn) : sc.w;
        const std::string dqn_file = "policies/scirl_dqn.h5";
        SolveResult solved =
            solve_and_save(ctx, linear_reward(phi, w_unit, split, nullptr, nullptr),
                           config.dqn.seed + 7919ULL + config.seed, dqn_file,
                           json{{"kind", "dqn"}, {"method", "scirl"}});
        final_policy = sc.policy;
        const double top1_classifier = top_k_match(*sc.policy, split.validation, 1);
        const double top1_dqn = top_k_match(*solved.acting, split.validation, 1);
        log("scirl: validation top-1 classifier {:.4f}, MDP solver {:.4f}", top1_classifier,
            top1_dqn);
        result["final_policy"] = {{"kind", "file"}, {"path", classifier_file}};
        result["policies"] = {
            {"classifier", {{"path", classifier_file}, {"validation_top1", top1_classifier}}},
            {"mdp_solver",
             {{"path", dqn_file},
              {"validation_top1", top1_dqn},
              {"validation_top3", top_k_match(*solved.acting, split.validation, 3)},
              {"dqn_iterations", solved.iterations}}}};
        result["scirl"] = {{"objective", cl.objective},
                           {"objective_at_zero", cl.objectives.front()},
                           {"best_iteration", cl.best_iteration},
                           {"iterations_run", cl.iterations_run},
                           {"classifier_train_accuracy", cl.train_accuracy},
                           {"decision_rule_train_match", sc.train_match},
                           {"samples", sc.samples},
                           {"lstd", lstd_info_json(sc.expert_mu->info())}};
        write_text_atomically(out_dir / "reward_weights.json",
                              json{{"features", phi.name()},
                                   {"dim", phi.dim()},
                                   {"w", vector_json(w_unit)},
                                   {"w_classifier", vector_json(sc.w)}}
                                  .dump(2));
      }
    }
  }

  summary.validation_top1 = top_k_match(*final_policy, split.validation, 1);
  summary.validation_top3 = top_k_match(*final_policy, split.validation, 3);
  summary.seconds = seconds_since(t0);
  result["stop_reason"] = summary.stop_reason;
  result["validation_top1"] = summary.validation_top1;
  result["validation_top3"] = summary.validation_top3;
  result["seconds"] = summary.seconds;
  // result.json last: its presence marks a finished run.
  write_text_atomically(out_dir / "result.json", result.dump(2));
  log("done in {:.1f}s: final policy top-1 {:.4f}, top-3 {:.4f} on validation", summary.seconds,
      summary.validation_top1, summary.validation_top3);
  return summary;
}

namespace {

// A SCIRL decision rule saved as JSON: its feature map is rebuilt (basis refitted and checked,
// or TRIL's model loaded) and v read back.
std::shared_ptr<const Policy> load_linear_score_policy(const fs::path& path) {
  json j;
  try {
    j = json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    fail("{}: not valid JSON: {}", path.string(), e.what());
  }
  const std::string where = path.string();
  require(j.is_object() && j.value("kind", "") == "linear_score", "{}: kind: expected linear_score",
          where);
  require(j.contains("features") && j["features"].is_object(), "{}: features: missing", where);
  const json& f = j["features"];
  const std::string type = f.value("type", "");
  std::shared_ptr<const FeatureMap> phi;
  if (type == "basis") {
    require(f.contains("basis"), "{}: features.basis: missing", where);
    phi = std::make_shared<irl::BasisFeatureMap>(
        irl::BasisFeatureMap::from_json(f["basis"], where + ": features.basis"));
  } else if (type == "tril") {
    require(f.contains("model") && f["model"].is_string() && f.contains("mode"),
            "{}: features: model / mode missing", where);
    phi = std::make_shared<il::TrilFeatures>(
        il::load_tril(path.parent_path() / f["model"].get<std::string>()),
        il::parse_feature_mode(f.value("mode", "")));
  } else {
    fail("{}: features.type: unknown '{}' (expected basis or tril)", where, type);
  }
  std::vector<double> v;
  try {
    v = j.at("v").get<std::vector<double>>();
  } catch (const json::exception&) {
    fail("{}: v: expected a list of numbers", where);
  }
  return std::make_shared<irl::LinearScorePolicy>(
      phi, Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())),
      j.value("name", "scirl"));
}

}  // namespace

std::shared_ptr<const Policy> load_policy_file(const fs::path& path) {
  if (path.extension() == ".json") return load_linear_score_policy(path);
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
  if (kind == "random") {
    require(fp.contains("obs_dim") && fp.contains("num_actions") && fp["obs_dim"].is_number() &&
                fp["num_actions"].is_number(),
            "{}: final_policy: obs_dim / num_actions missing", result_path.string());
    return std::make_shared<RandomPolicy>(fp["obs_dim"].get<int>(), fp["num_actions"].get<int>());
  }
  require(kind == "mixture", "{}: final_policy.kind: unknown '{}'", result_path.string(), kind);
  std::vector<std::shared_ptr<const Policy>> components;
  for (const auto& p : fp.at("paths"))
    components.push_back(load_policy_file(run_dir / p.get<std::string>()));
  return std::make_shared<MixturePolicy>(components, fp.at("weights").get<std::vector<double>>());
}

}  // namespace batchirl
