#include "batchirl/exp/ope.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <vector>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/data/io.h"
#include "batchirl/methods/bc_method.h"
#include "batchirl/methods/lstd_mu_method.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/run_reward.h"
#include "batchirl/methods/run_settings.h"
#include "batchirl/methods/scirl_method.h"
#include "batchirl/methods/tril_dsfn_method.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

IrlConfig run_config(const fs::path& run_dir) {
  require(fs::is_directory(run_dir), "run {}: no such directory", run_dir.string());
  const fs::path path = run_dir / "config.toml";
  require(fs::exists(path), "run {}: no config.toml (not a batchirl irl run)", run_dir.string());
  return load_irl_config(path);
}

// What result.json says about the run's data and split.
struct RunSplit {
  std::string data;       // the dataset the run learned from, as given ("" if unnamed)
  std::string env_id;     // its env id
  int data_episodes = 0;  // the run was given the file's first that many (0: all)
  bool recorded = false;  // train/validation ids are in result.json
  std::set<int> seen;     // train ∪ validation
};

RunSplit run_split(const fs::path& run_dir) {
  const fs::path path = run_dir / "result.json";
  const std::string where = path.string();
  require(fs::exists(path), "run {}: no result.json (not a finished batchirl irl run)",
          run_dir.string());
  json result;
  try {
    result = json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    fail("{}: not valid JSON: {}", where, e.what());
  }
  require(result.is_object(), "{}: not a JSON object", where);
  RunSplit s;
  reading_json(where, [&] {
    if (result.contains("data") && result["data"].is_string()) s.data = result["data"];
    s.env_id = result.value("env_id", std::string());
    s.data_episodes = result.value("data_episodes", 0);
    s.recorded = result.contains("train_episodes") && result.contains("validation_episodes");
    if (s.recorded)
      for (const char* key : {"train_episodes", "validation_episodes"})
        for (int e : result[key].get<std::vector<int>>()) s.seen.insert(e);
  });
  return s;
}

bool same_file(const std::string& a, const fs::path& b) {
  std::error_code ec;
  return !a.empty() && fs::exists(a, ec) && fs::equivalent(a, b, ec);
}

bool rewards_constant(const Dataset& d) {
  return std::all_of(d.rewards.begin(), d.rewards.end(),
                     [&](double r) { return r == d.rewards.front(); });
}

// The run's π0 is behaviour cloning: the bc method, or a baseline with [baseline] pi0 = "bc".
bool pi0_is_bc(const IrlConfig& c) {
  return c.method == kBcMethod ||
         ((c.method == kLstdMuMethod || c.method == kScirlMethod) && c.baseline.pi0 == "bc");
}

struct Behaviour {
  std::shared_ptr<const Policy> policy;
  json record;
};

Behaviour load_behaviour(const std::string& which, const fs::path& run_dir, const IrlConfig& c) {
  const std::string run = run_dir.string();
  fs::path file;
  if (which == "pi0") {
    file = run_dir / "tril.h5";
    require(fs::exists(file),
            "run {}: no tril.h5 (the run's π0; method {} writes none): pass --behaviour FILE", run,
            c.method);
  } else if (which == "bc") {
    file = run_dir / "bc.h5";
    if (!fs::exists(file) && pi0_is_bc(c)) file = run_dir / "tril.h5";
    require(fs::exists(file),
            "run {}: no BC model (bc.h5; the run's π0 in tril.h5 is {}): pass --behaviour pi0 or "
            "a policy FILE",
            run, c.method == "random" ? "absent" : "TRIL");
  } else {
    file = which;
    require(fs::exists(file),
            "ope: --behaviour: {}: no such file (expected pi0, bc or a policy "
            "file)",
            which);
  }
  Behaviour b;
  b.policy = load_policy_file(file);
  b.record = {{"kind", which == "pi0" || which == "bc" ? which : "file"},
              {"file", file.string()},
              {"policy", b.policy->name()}};
  return b;
}

}  // namespace

double run_gamma(const fs::path& run_dir) {
  const IrlConfig c = run_config(run_dir);
  if (c.method == kTrilDsfnMethod) return c.dsfn.gamma;
  if (c.method == kLstdMuMethod || c.method == kScirlMethod) return c.baseline.lstd.gamma;
  return c.dqn.gamma;
}

json run_ope(const OpeRunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  require(o.method == "fqe" || o.method == "wis" || o.method == "both",
          "ope: --method: unknown '{}' (expected fqe, wis or both)", o.method);
  require(o.reward.empty() || o.reward == "recorded" || o.reward == "learned",
          "ope: --reward: unknown '{}' (expected recorded or learned)", o.reward);
  require(o.episodes.empty() || o.episodes == "test" || o.episodes == "all",
          "ope: --episodes: unknown '{}' (expected test or all)", o.episodes);
  if (o.gamma)
    require(std::isfinite(*o.gamma) && *o.gamma >= 0 && *o.gamma < 1,
            "ope: --gamma: must be in [0, 1), got {}", *o.gamma);
  const std::string run = o.run_dir.string();
  const IrlConfig config = run_config(o.run_dir);
  const RunSplit split = run_split(o.run_dir);
  const std::shared_ptr<const Policy> policy = load_run_policy(o.run_dir);
  // A mixture is a per-episode draw of one component (as eval rolls it out): each component is
  // estimated and the values combined.
  std::vector<std::shared_ptr<const Policy>> parts{policy};
  std::vector<double> weights{1.0};
  if (const auto* mixture = dynamic_cast<const MixturePolicy*>(policy.get())) {
    parts = mixture->components();
    weights = mixture->weights();
  }
  if (!o.stochastic)
    for (auto& p : parts) p = as_evaluated(p);
  const bool fqe_wanted = o.method != "wis", wis_wanted = o.method != "fqe";
  std::optional<Behaviour> behaviour;
  if (wis_wanted) behaviour = load_behaviour(o.behaviour, o.run_dir, config);

  DatasetReadOptions read;
  if (detect_format_for_reading(o.data) == DatasetFormat::kMimicSepsis) {
    // The cohort's mapping is the run's: its env_id names the task.
    if (split.env_id == "mimic-sepsis-full25") read.mimic_sepsis.task = MimicSepsisTask::kFull25;
    read.mimic_sepsis.keep_dose_features = o.keep_dose_features;
  } else {
    require(!o.keep_dose_features,
            "{}: --keep-dose-features applies to mimic-sepsis cohorts, this is {}", o.data.string(),
            format_name(detect_format_for_reading(o.data)));
  }
  const Dataset file = load_dataset(o.data, read);
  const std::string data = o.data.string();
  require(file.num_transitions() > 0, "{}: the dataset is empty", data);
  require(file.action_kind == ActionKind::kDiscrete,
          "{}: the dataset has continuous actions; ope needs discrete ones", data);
  require(split.env_id.empty() || file.env_id.empty() || split.env_id == file.env_id,
          "run {}: trained on {} data, {} is {}", run, split.env_id, data, file.env_id);

  // Which episodes: the run's unseen ones, or all.
  const bool own_file = same_file(split.data, o.data);
  std::vector<int> unseen;
  int seen_in_file = 0;
  for (int e = 0; e < file.num_episodes(); ++e) {
    // Ids index the file's first data_episodes episodes (0: the whole file, older runs).
    const bool within = split.data_episodes == 0 || e < split.data_episodes;
    if (within && split.seen.count(e)) {
      ++seen_in_file;
    } else {
      unseen.push_back(e);
    }
  }
  std::string episodes = o.episodes;
  if (episodes.empty()) episodes = split.recorded && own_file && !unseen.empty() ? "test" : "all";
  json seen_by_run = nullptr;
  Dataset d;
  if (episodes == "test") {
    require(split.recorded,
            "run {}: result.json records no train/validation episodes, so --episodes test cannot "
            "tell the held-out ones (use --episodes all)",
            run);
    require(own_file,
            "ope: --episodes test: {} is not the run's dataset (result.json: data = '{}'), so the "
            "run's episode ids do not apply (use --episodes all)",
            data, split.data);
    require(!unseen.empty(),
            "ope: --episodes test: run {} saw all {} episodes of {} (no test split); nothing is "
            "held out (use --episodes all, or a separately recorded file)",
            run, file.num_episodes(), data);
    d = file.subset(unseen);
    seen_by_run = 0;
  } else {
    d = file;
    if (split.recorded && own_file) seen_by_run = seen_in_file;
  }

  // The reward.
  std::string reward = o.reward;
  if (reward.empty()) {
    if (!rewards_constant(file)) {
      reward = "recorded";
    } else {
      require(method_learns_reward(config.method),
              "ope: {}: the recorded reward is {} on every transition, and run {} (method {}) "
              "learns no reward; pass --reward recorded to evaluate it anyway",
              data, file.rewards.front(), run, config.method);
      reward = "learned";
    }
  }
  OpeRewards rewards;
  json features = nullptr;
  if (reward == "recorded") {
    rewards = recorded_rewards(d);
  } else {
    const RunReward rr = load_run_reward(o.run_dir, file.env_id);
    rewards = linear_rewards(d, *rr.phi, rr.w);
    features = rr.phi->name();
  }

  const double gamma = o.gamma ? *o.gamma : run_gamma(o.run_dir);
  json j;
  j["data"] = data;
  j["run"] = run;
  j["run_method"] = config.method;
  j["policy"] = policy->name();
  j["acting"] = o.stochastic ? "stochastic" : "greedy";
  j["env_id"] = file.env_id;
  j["reward"] = reward;
  j["features"] = features;
  j["gamma"] = gamma;
  j["gamma_from"] = o.gamma ? "option" : "run";
  j["episodes"] = episodes;
  j["episode_count"] = d.num_episodes();
  j["transitions"] = d.num_transitions();
  j["seen_by_run"] = seen_by_run;
  j["seed"] = o.seed;
  // How much of these episodes shows the policy's actions (eval/ope.h action_support): with the
  // behaviour model WIS uses, else the run's π0 where it has one, else the logged actions only.
  {
    std::optional<Behaviour> b = behaviour;
    if (!b) {
      try {
        b = load_behaviour("pi0", o.run_dir, config);
      } catch (const Error&) {
        // No π0 in this run (random): the logged-action share alone.
      }
    }
    ActionSupport support;
    double supported = 0.0;
    support.logged_action_share = 0.0;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const ActionSupport part = action_support(d, *parts[k], b ? b->policy.get() : nullptr);
      support.logged_action_share += weights[k] * part.logged_action_share;
      if (part.behaviour_supported_share) supported += weights[k] * *part.behaviour_supported_share;
    }
    if (b) support.behaviour_supported_share = supported;
    support.warning = support_warning(support);
    j["support"] = to_json(support);
    if (b) j["support"]["behaviour"] = b->record;
  }
  if (fqe_wanted) {
    FqeSettings s = o.fqe;
    s.gamma = gamma;
    s.seed = o.seed;
    std::vector<OpeResult> r;
    for (const auto& p : parts) r.push_back(fqe(d, *p, rewards, s));
    j["fqe"] = to_json(r.size() == 1 ? r.front() : combine_mixture(r, weights));
  }
  if (wis_wanted) {
    WisSettings s = o.wis;
    s.gamma = gamma;
    s.seed = o.seed;
    j["behaviour"] = behaviour->record;
    std::vector<OpeResult> r;
    for (const auto& p : parts) r.push_back(wis(d, *p, *behaviour->policy, rewards, s));
    j["wis"] = to_json(r.size() == 1 ? r.front() : combine_mixture(r, weights));
  }
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return j;
}

}  // namespace batchirl
