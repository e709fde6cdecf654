#include "batchirl/exp/experiment.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <optional>
#include <regex>
#include <set>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/dir_lock.h"
#include "batchirl/core/error.h"
#include "batchirl/core/fnv1a.h"
#include "batchirl/core/progress.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/io.h"
#include "batchirl/env/env.h"
#include "batchirl/env/hypercube_nav.h"
#include "batchirl/eval/collect.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/eval/sepsis.h"
#include "batchirl/eval/transfer.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/exp/ope.h"
#include "batchirl/exp/process_pool.h"
#include "batchirl/exp/report.h"
#include "batchirl/exp/transfer.h"
#include "batchirl/il/hypercube.h"
#include "batchirl/methods/run_reward.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/rl/expert_preset.h"
#include "batchirl/rl/rollout.h"
#include "batchirl/rl/softmax_q_policy.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Largest seed a grid may name: s·kTrialSeedStride must stay far from 2^64.
constexpr uint64_t kMaxSeed = 1'000'000'000;

void check_keys(const json& j, std::initializer_list<const char*> known, const std::string& where) {
  require(j.is_object(), "{}: must be a table", where);
  for (const auto& [key, value] : j.items()) {
    bool ok = false;
    for (const char* k : known) ok = ok || key == k;
    require(ok, "{}: unknown key '{}' (known: {})", where, key, fmt::join(known, ", "));
  }
}

const json& required_list(const json& j, const char* key, const std::string& source) {
  require(j.contains(key), "{}: {}: missing (a list)", source, key);
  const json& v = j.at(key);
  require(v.is_array(), "{}: {}: must be a list, got {}", source, key, v.dump());
  require(!v.empty(), "{}: {}: must not be empty", source, key);
  return v;
}

std::vector<std::string> string_list(const json& j, const char* key, const std::string& source) {
  std::vector<std::string> out;
  const json& v = required_list(j, key, source);
  for (std::size_t i = 0; i < v.size(); ++i) {
    require(v[i].is_string(), "{}: {}[{}]: must be a string, got {}", source, key, i, v[i].dump());
    const std::string s = v[i].get<std::string>();
    require(std::find(out.begin(), out.end(), s) == out.end(), "{}: {}[{}]: '{}' is repeated",
            source, key, i, s);
    out.push_back(s);
  }
  return out;
}

// Non-negative integers in [lo, hi], no repeats.
std::vector<int64_t> int_list(const json& j, const char* key, int64_t lo, int64_t hi,
                              const std::string& source) {
  std::vector<int64_t> out;
  const json& v = required_list(j, key, source);
  for (std::size_t i = 0; i < v.size(); ++i) {
    require(v[i].is_number_integer(), "{}: {}[{}]: must be an integer, got {}", source, key, i,
            v[i].dump());
    const int64_t x = v[i].get<int64_t>();
    require(x >= lo && x <= hi, "{}: {}[{}]: must be in [{}, {}], got {}", source, key, i, lo, hi,
            x);
    require(std::find(out.begin(), out.end(), x) == out.end(), "{}: {}[{}]: {} is repeated", source,
            key, i, x);
    out.push_back(x);
  }
  return out;
}

void read_string(const json& j, const char* key, std::string& out, const std::string& where) {
  if (!j.contains(key)) return;
  require(j.at(key).is_string(), "{}.{}: must be a string, got {}", where, key, j.at(key).dump());
  out = j.at(key).get<std::string>();
}

uint64_t block_seed(uint64_t seed) { return seed * kTrialSeedStride; }

int max_size(const ExperimentConfig& c) {
  return *std::max_element(c.sizes.begin(), c.sizes.end());
}

// FNV-1a of a file's bytes, as 16 hex digits.
std::string file_fingerprint(const fs::path& path) {
  const std::string bytes = read_text_file(path);
  return fmt::format("{:016x}", fnv1a(bytes.data(), bytes.size()));
}

// The cached-demonstration rule of one (env, seed), compared before reusing a cache.
json demo_rule(const ExperimentConfig& c, const std::string& env, uint64_t seed) {
  json rule = {{"env", env},
               {"expert", c.expert_path(env)},
               {"demo_start_seed", block_seed(seed) + c.demos.seed},
               {"heldout_start_seed", block_seed(seed) + c.demos.heldout_seed},
               {"heldout_episodes", c.demos.heldout_episodes}};
  // Only when not greedy, so caches recorded before softmax demonstrations stay valid. Subsampling
  // is applied per cell to the cached whole episodes, so it is not part of the rule.
  if (c.demos.policy != "greedy") {
    rule["policy"] = c.demos.policy;
    rule["tau"] = c.demos.tau;
  }
  if (!std::isnan(c.demos.min_return)) rule["min_return"] = c.demos.min_return;  // same reason
  if (!c.demos.files.empty()) {
    // The copy in <out>/demos/ stands for the file as it was: a changed file must not mix with
    // cells run on the old one (prepare_demos refuses it).
    const fs::path file = prepared_demos_path(c.demos, env, seed);
    rule["files"] = file.string();
    rule["file_fingerprint"] = fs::exists(file) ? file_fingerprint(file) : std::string();
  }
  return rule;
}

fs::path meta_path(const fs::path& out, const std::string& env, uint64_t seed) {
  return out / "demos" / env / fmt::format("seed-{}.json", seed);
}

// Appends the items of b missing from a (grids may grow: new axes values join an output dir).
template <typename T>
std::vector<T> merged(std::vector<T> a, const std::vector<T>& b) {
  for (const T& x : b) {
    if (std::find(a.begin(), a.end(), x) == a.end()) a.push_back(x);
  }
  return a;
}

// A variant name becomes part of a directory name and a CSV field: a letter, then letters,
// digits, '_' or '-'.
bool valid_variant_name(const std::string& name) {
  if (name.empty() || name.size() > 64 || !std::isalpha(static_cast<unsigned char>(name[0])))
    return false;
  return std::all_of(name.begin(), name.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
  });
}

// Patient cells (a clinician cohort, a prepared dataset) are scored on the test patients the
// run holds out: [irl] and every variant must hold some.
void check_test_fraction(const ExperimentConfig& c, const std::string& where) {
  std::vector<std::pair<std::string, json>> tables{{"irl", c.irl}};
  for (const auto& [name, override_table] : c.variants) {
    json merged_irl = c.irl;
    merged_irl.merge_patch(override_table);
    tables.emplace_back("variants." + name, merged_irl);
  }
  for (const auto& [name, table] : tables) {
    const IrlConfig irl = irl_config_from_json(table, where + ": " + name);
    require(irl.test_fraction > 0,
            "{}: {}.test_fraction: must be > 0 (action match is measured on test patients the "
            "run never sees), got {}",
            where, name, irl.test_fraction);
  }
}

// Every method listed must run on (s, a)-only data (MethodSpec::needs_next_observations; gmmil
// compares (s, a) occupancies only).
void check_methods_without_next(const ExperimentConfig& c, const std::string& why) {
  for (std::size_t i = 0; i < c.methods.size(); ++i) {
    if (c.methods[i] == kGmmilMethod) continue;
    require(!find_method(c.methods[i]).needs_next_observations,
            "{}: methods[{}]: {} needs next observations (s'), and {} gives the cells none ({} "
            "run without)",
            c.source, i, c.methods[i], why, methods_without_next_observations_text());
  }
}

}  // namespace

void record_experiment(const ExperimentConfig& c, const fs::path& out) {
  const fs::path path = out / "experiment.json";
  json record = c.to_json();
  if (fs::exists(path)) {
    json old;
    try {
      old = json::parse(read_text_file(path));
    } catch (const json::exception& e) {
      fail("{}: not valid JSON: {}", path.string(), e.what());
    }
    // Envs are an axis too: a grid over some of the directory's envs may run into it (e.g. to
    // redo one env's cells), but an env must keep its expert.
    json old_shared = old.value("shared", json::object()), now_shared = c.shared_settings();
    json experts = old_shared.value("experts", json::object());
    const json now_experts = now_shared.value("experts", json::object());
    for (const auto& [env, expert] : now_experts.items()) {
      // Read without operator[], which would insert a null for an env new to the directory
      // (the message's arguments are evaluated whether or not the check fails).
      const json recorded = experts.value(env, json());
      require(recorded.is_null() || recorded == expert,
              "{}: {}'s demonstrations were recorded from expert {}, but {} names {}; use another "
              "--out",
              path.string(), env, recorded.dump(), c.source, expert.dump());
      experts[env] = expert;
    }
    old_shared.erase("experts");
    now_shared.erase("experts");
    // [demos] as bound (defaults filled), so keys added to it since a directory was made do not
    // make that directory's settings "other".
    if (old_shared.contains("demos")) {
      old_shared["demos"] =
          json::parse(settings_to_json(settings_from_json<GridDemoSettings>(
                                           old_shared["demos"], path.string() + ": demos"))
                          .dump());
    }
    require(old_shared == now_shared,
            "{}: this output directory was made with other shared settings ([irl], [demos], "
            "[eval] or [transfer]) than {}; use another --out",
            path.string(), c.source);
    if (!experts.empty()) record["shared"]["experts"] = experts;
    // Variants are an axis (new ones may join), but one name must keep one meaning.
    json variants = old.value("variants", json::object());
    for (const auto& [name, override_table] : c.variants) {
      if (variants.contains(name) && variants[name] != override_table) {
        fail(
            "{}: variant '{}' was run with other settings ({}) than {} gives it ({}); rename it "
            "or use another --out",
            path.string(), name, variants[name].dump(), c.source, override_table.dump());
      }
      variants[name] = override_table;
    }
    if (!variants.empty()) record["variants"] = variants;
    record["envs"] = merged(old.value("envs", std::vector<std::string>{}), c.envs);
    std::vector<int> sizes = merged(old.value("sizes", std::vector<int>{}), c.sizes);
    std::sort(sizes.begin(), sizes.end());
    record["sizes"] = sizes;
    record["methods"] = merged(old.value("methods", std::vector<std::string>{}), c.methods);
    record["seeds"] = merged(old.value("seeds", std::vector<uint64_t>{}), c.seeds);
  }
  write_text_atomically(path, record.dump(2));
}

std::string ExperimentConfig::expert_path(const std::string& env) const {
  auto it = experts.find(env);
  if (it != experts.end()) return it->second;
  if (il::is_hypercube_env(env)) return kHandCraftedExpert;
  if (env == "Sepsis-Sim-v2") return kClinicianExpert;
  return (fs::path(experts_dir) / env / "model.h5").string();
}

void validate(const GridDemoSettings& s) {
  require(s.seed < kTrialSeedStride, "seed: must be < {}, got {}", kTrialSeedStride, s.seed);
  require(s.heldout_episodes >= 1 && s.heldout_episodes <= static_cast<int>(kTrialSeedStride / 2),
          "heldout_episodes: must be in [1, {}], got {}", kTrialSeedStride / 2, s.heldout_episodes);
  require(s.heldout_seed < kTrialSeedStride, "heldout_seed: must be < {}, got {}", kTrialSeedStride,
          s.heldout_seed);
  require(s.policy == "greedy" || s.policy == "softmax",
          "policy: unknown '{}' (expected greedy or softmax)", s.policy);
  if (s.policy == "softmax") {
    require(std::isfinite(s.tau) && s.tau > 0,
            "tau: must be finite and > 0 with policy softmax, "
            "got {}",
            s.tau);
  } else {
    require(s.tau == 0, "tau: is the temperature of policy = \"softmax\"; policy is {}", s.policy);
  }
  require(s.subsample >= 1, "subsample: must be >= 1, got {}", s.subsample);
  require(s.subsample_offset >= 0 && s.subsample_offset < s.subsample,
          "subsample_offset: must be in [0, subsample = {}), got {}", s.subsample,
          s.subsample_offset);
  require(std::isnan(s.min_return) || std::isfinite(s.min_return),
          "min_return: must be finite (or absent: no filter), got {}", s.min_return);
  if (!s.files.empty()) {
    require(std::isnan(s.min_return),
            "files: prepared files are used as they are; min_return filters a recording (filter "
            "the episodes when preparing the files)");
    // Only {env} and {seed}: anything else in braces is a typo that would name a file no one made.
    const std::string rest = std::regex_replace(s.files, std::regex(R"(\{(env|seed)\})"), "");
    require(rest.find_first_of("{}") == std::string::npos,
            "files: \"{}\": only {{env}} and {{seed}} may stand in braces", s.files);
  }
}

fs::path prepared_demos_path(const GridDemoSettings& demos, const std::string& env, uint64_t seed) {
  std::string p = std::regex_replace(demos.files, std::regex(R"(\{env\})"), env);
  p = std::regex_replace(p, std::regex(R"(\{seed\})"), std::to_string(seed));
  return fs::path(p);
}

void validate(const GridTransferSettings& s) {
  const std::vector<std::string>& kinds = transfer_reward_kinds();
  for (std::size_t i = 0; i < s.rewards.size(); ++i) {
    require(std::find(kinds.begin(), kinds.end(), s.rewards[i]) != kinds.end(),
            "rewards[{}]: unknown '{}' (expected learned, random or zero)", i, s.rewards[i]);
    require(
        std::find(s.rewards.begin(), s.rewards.begin() + i, s.rewards[i]) == s.rewards.begin() + i,
        "rewards[{}]: '{}' is repeated", i, s.rewards[i]);
  }
  require(s.episodes >= 1 && s.episodes <= static_cast<int>(kTrialSeedStride / 2),
          "episodes: must be in [1, {}], got {}", kTrialSeedStride / 2, s.episodes);
  require(s.steps >= 0, "steps: must be >= 0 (0 = the env's expert preset), got {}", s.steps);
  require(s.seed < kTrialSeedStride, "seed: must be < {}, got {}", kTrialSeedStride, s.seed);
}

void validate(const GridOpeSettings& s) {
  for (std::size_t i = 0; i < s.estimators.size(); ++i) {
    require(s.estimators[i] == "fqe" || s.estimators[i] == "wis",
            "estimators[{}]: unknown '{}' (expected fqe or wis)", i, s.estimators[i]);
    require(std::find(s.estimators.begin(), s.estimators.begin() + i, s.estimators[i]) ==
                s.estimators.begin() + i,
            "estimators[{}]: '{}' is repeated", i, s.estimators[i]);
  }
  require(s.iterations > 0, "iterations: must be > 0, got {}", s.iterations);
  require(s.seed < kTrialSeedStride, "seed: must be < {}, got {}", kTrialSeedStride, s.seed);
}

void validate(const GridEvalSettings& s) {
  require(s.episodes >= 1 && s.episodes <= static_cast<int>(kTrialSeedStride / 2),
          "episodes: must be in [1, {}], got {}", kTrialSeedStride / 2, s.episodes);
  require(s.seed < kTrialSeedStride, "seed: must be < {}, got {}", kTrialSeedStride, s.seed);
}

json ExperimentConfig::shared_settings() const {
  json experts_json = json::object();
  for (const std::string& env : envs) experts_json[env] = expert_path(env);
  json shared = {{"irl", irl},
                 {"demos", settings_to_json(demos)},
                 {"eval", settings_to_json(eval)},
                 {"experts", experts_json}};
  if (!transfer.rewards.empty()) shared["transfer"] = settings_to_json(transfer);
  if (!ope.estimators.empty()) shared["ope"] = settings_to_json(ope);
  // Only when written, so directories made before [gmmil] existed stay reusable.
  if (!gmmil.empty()) shared["gmmil"] = gmmil;
  if (!data.empty()) {
    shared["data"] = data;
    shared.erase("experts");
  }
  // Through text: a NaN setting ([demos] min_return unset) is null, and null equals null where
  // NaN never equals itself.
  return json::parse(shared.dump());
}

json ExperimentConfig::to_json() const {
  json j = {{"source", source},   {"envs", envs},   {"sizes", sizes},
            {"methods", methods}, {"seeds", seeds}, {"shared", shared_settings()}};
  if (!variants.empty()) j["variants"] = json(variants);
  return j;
}

ExperimentConfig experiment_from_json(const json& j, const std::string& source) {
  ExperimentConfig c;
  c.source = source;
  require(j.is_object(), "{}: must be a TOML table", source);
  check_keys(j,
             {"envs", "sizes", "methods", "seeds", "experts_dir", "experts", "demos", "eval",
              "transfer", "ope", "irl", "variants", "gmmil", "out"},
             source);

  c.envs = string_list(j, "envs", source);
  const std::vector<std::string> known_envs = env_ids();
  for (std::size_t i = 0; i < c.envs.size(); ++i) {
    require(std::find(known_envs.begin(), known_envs.end(), c.envs[i]) != known_envs.end(),
            "{}: envs[{}]: unknown environment '{}' (known: {})", source, i, c.envs[i],
            fmt::join(known_envs, ", "));
  }
  for (int64_t n : int_list(j, "sizes", 1, kTrialSeedStride / 2, source)) {
    c.sizes.push_back(static_cast<int>(n));
  }
  c.methods = string_list(j, "methods", source);
  for (std::size_t i = 0; i < c.methods.size(); ++i) {
    if (c.methods[i] == kGmmilMethod) continue;  // not a batch method (see kGmmilMethod)
    try {
      find_method(c.methods[i]);
    } catch (const Error& e) {
      fail("{}: methods[{}]: {}", source, i, e.what());
    }
  }
  for (int64_t s : int_list(j, "seeds", 0, static_cast<int64_t>(kMaxSeed), source)) {
    c.seeds.push_back(static_cast<uint64_t>(s));
  }

  read_string(j, "experts_dir", c.experts_dir, source);
  read_string(j, "out", c.out, source);
  if (j.contains("experts")) {
    const std::string where = source + ": experts";
    require(j.at("experts").is_object(), "{}: must be a table (env id = model path)", where);
    for (const auto& [env, path] : j.at("experts").items()) {
      require(std::find(c.envs.begin(), c.envs.end(), env) != c.envs.end(),
              "{}: '{}' is not one of envs", where, env);
      require(path.is_string(), "{}.\"{}\": must be a path string, got {}", where, env,
              path.dump());
      c.experts[env] = path.get<std::string>();
    }
  }
  if (j.contains("demos"))
    c.demos = settings_from_json<GridDemoSettings>(j.at("demos"), source + ": demos");
  if (j.contains("eval"))
    c.eval = settings_from_json<GridEvalSettings>(j.at("eval"), source + ": eval");
  if (j.contains("transfer"))
    c.transfer = settings_from_json<GridTransferSettings>(j.at("transfer"), source + ": transfer");
  if (j.contains("ope")) c.ope = settings_from_json<GridOpeSettings>(j.at("ope"), source + ": ope");

  // The start-state ranges of a trial (transfer's only when it runs, online selection's below):
  // inside its block and pairwise disjoint, so no evaluation or held-out episode starts where a
  // demonstration did.
  struct Range {
    std::string name;
    uint64_t begin, end;
    bool online = false;  // online selection ranges may overlap each other (separate cells)
  };
  std::vector<Range> ranges = {
      {std::isnan(c.demos.min_return) ? "demos.seed + max(sizes)"
                                      : "demos.seed + 20 * max(sizes) (min_return)",
       c.demos.seed,
       c.demos.seed + static_cast<uint64_t>(max_size(c)) *
                          (std::isnan(c.demos.min_return) ? 1u : kMinReturnAttempts)},
      {"eval.seed + eval.episodes", c.eval.seed,
       c.eval.seed + static_cast<uint64_t>(c.eval.episodes)},
      {"demos.heldout_seed + demos.heldout_episodes", c.demos.heldout_seed,
       c.demos.heldout_seed + static_cast<uint64_t>(c.demos.heldout_episodes)}};
  if (!c.transfer.rewards.empty()) {
    ranges.push_back({"transfer.seed + transfer.episodes", c.transfer.seed,
                      c.transfer.seed + static_cast<uint64_t>(c.transfer.episodes)});
  }
  if (j.contains("irl")) {
    const std::string where = source + ": irl";
    require(j.at("irl").is_object(), "{}: must be a table", where);
    for (const char* key : {"method", "seed"}) {
      require(!j.at("irl").contains(key), "{}.{}: set per cell by the grid (use {}s = [...])",
              where, key, key);
    }
    c.irl = j.at("irl");
    irl_config_from_json(c.irl, where);  // every error up front, not in the first cell
  }
  if (j.contains("variants")) {
    const std::string where = source + ": variants";
    const json& v = j.at("variants");
    require(v.is_object() && !v.empty(),
            "{}: must be a table of [variants.<name>] tables ([irl]-style overrides), got {}",
            where, v.dump());
    for (const auto& [name, override_table] : v.items()) {
      require(valid_variant_name(name),
              "{}: '{}' is not a variant name (a letter, then letters, digits, '_' or '-')", where,
              name);
      const std::string at = where + "." + name;
      require(override_table.is_object(), "{}: must be a table ([irl]-style overrides), got {}", at,
              override_table.dump());
      for (const char* key : {"method", "seed"}) {
        require(!override_table.contains(key), "{}.{}: set per cell by the grid (use {}s = [...])",
                at, key, key);
      }
      json patch = override_table;
      if (patch.contains("methods")) {
        std::vector<std::string> applies = string_list(patch, "methods", at);
        for (const std::string& m : applies) {
          require(std::find(c.methods.begin(), c.methods.end(), m) != c.methods.end(),
                  "{}.methods: '{}' is not one of the grid's methods", at, m);
        }
        c.variant_methods[name] = std::move(applies);
        patch.erase("methods");
      }
      json merged_irl = c.irl;
      merged_irl.merge_patch(patch);
      irl_config_from_json(merged_irl, at);  // the merged table must be a whole valid config
      c.variants[name] = patch;
    }
  }
  const bool lists_gmmil =
      std::find(c.methods.begin(), c.methods.end(), kGmmilMethod) != c.methods.end();
  if (j.contains("gmmil")) {
    const std::string where = source + ": gmmil";
    require(j.at("gmmil").is_object(), "{}: must be a table", where);
    require(!j.at("gmmil").contains("seed"),
            "{}.seed: set per cell by the grid (use seeds = [...])", where);
    require(lists_gmmil, "{}: no cell runs gmmil (methods does not list it)", where);
    c.gmmil = j.at("gmmil");
    validate(settings_from_json<il::GmmilSettings>(c.gmmil, where));
  }
  if (lists_gmmil) {
    require(c.variants_of(kGmmilMethod) == std::vector<std::string>{""},
            "{}: variants are [irl] overrides and gmmil takes no [irl]: run gmmil in a grid "
            "without [variants]",
            source);
  }
  if (!c.demos.keep_next) check_methods_without_next(c, "demos.keep_next = false");
  // [online_selection] (not batch) only where the method can select online, refused here rather
  // than cell by cell.
  for (const std::string& m : c.methods) {
    if (m == kGmmilMethod) continue;
    for (const std::string& v : c.variants_of(m)) {
      Cell cell;
      cell.method = m;
      cell.variant = v;
      const std::string at = v.empty() ? std::string("irl.") : "variants." + v + ".";
      const OnlineSelectionSettings o = cell_irl_config(c, cell).online_selection;  // trial 0
      if (o.every == 0) continue;
      require(find_method(m).online_selection,
              "{}: {}online_selection.every: method {} does not select online ({} do; give the "
              "variant methods = [...])",
              source, at, m, methods_with_online_selection_text());
      // The method's own rules for it (bc and tril need tril.stopping = "fixed"), before any cell.
      try {
        irl_settings_as_run(cell_irl_config(c, cell));
      } catch (const Error& e) {
        fail("{}: {}: method {}: {}", source, at.substr(0, at.size() - 1), m, e.what());
      }
      ranges.push_back(
          {fmt::format("{}online_selection.start_seed + {}", at, kOnlineSelectionSeeds),
           o.start_seed, o.end_seed, true});
    }
  }
  for (std::size_t a = 0; a < ranges.size(); ++a) {
    require(ranges[a].end <= kTrialSeedStride, "{}: {} = {} passes the trial's seed block of {}",
            source, ranges[a].name, ranges[a].end, kTrialSeedStride);
    for (std::size_t b = a + 1; b < ranges.size(); ++b) {
      if (ranges[a].online && ranges[b].online) continue;
      require(ranges[a].end <= ranges[b].begin || ranges[b].end <= ranges[a].begin,
              "{}: start seeds overlap: [{}, {}) from {} and [{}, {}) from {}", source,
              ranges[a].begin, ranges[a].end, ranges[a].name, ranges[b].begin, ranges[b].end,
              ranges[b].name);
    }
  }
  for (const std::string& env : c.envs) {
    require(c.demos.policy == "greedy" || (c.expert_path(env) != kHandCraftedExpert &&
                                           c.expert_path(env) != kClinicianExpert),
            "{}: demos.policy = \"{}\" samples a Q-network expert; {}'s expert is {}", source,
            c.demos.policy, env, c.expert_path(env));
    if (c.expert_path(env) == kHandCraftedExpert) {
      require(il::is_hypercube_env(env),
              "{}: experts.\"{}\": the hand-crafted expert is the HypercubeNav envs'", source, env);
    }
    if (lists_gmmil) {
      require(c.expert_path(env) != kClinicianExpert,
              "{}: gmmil learns in a simulator; {}'s clinician cohort has no expert model to "
              "compare with in it",
              source, env);
    }
    if (c.expert_path(env) != kClinicianExpert) continue;
    require(c.demos.files.empty(),
            "{}: demos.files: {}'s demonstrations are the clinician's cohort (use --data for a "
            "prepared cohort)",
            source, env);
    require(env == "Sepsis-Sim-v2", "{}: experts.\"{}\": the clinician is Sepsis-Sim-v2's", source,
            env);
    check_test_fraction(c, fmt::format("{} (the clinician cohort of {})", source, env));
  }
  return c;
}

void use_dataset(ExperimentConfig& config, const fs::path& file) {
  const Dataset d = load_dataset(file);
  config.data = file.string();
  config.envs = {d.env_id.empty() ? file.stem().string() : d.env_id};
  config.sizes = {d.num_episodes()};
  config.experts.clear();
  require(config.transfer.rewards.empty(),
          "{}: [transfer] needs a simulator; a grid with --data {} cannot run it", config.source,
          file.string());
  require(
      std::find(config.methods.begin(), config.methods.end(), kGmmilMethod) == config.methods.end(),
      "{}: gmmil learns in a simulator; a grid with --data {} cannot run it", config.source,
      file.string());
  check_test_fraction(config, fmt::format("{} with --data {}", config.source, file.string()));
  require(config.demos.files.empty(),
          "{}: demos.files names prepared demonstrations per trial; --data {} replaces them all "
          "(give one or the other)",
          config.source, file.string());
  if (!d.has_next_observations())
    check_methods_without_next(config,
                               fmt::format("--data {} (an (s, a)-only dataset)", file.string()));
}

ExperimentConfig load_experiment(const fs::path& toml_path) {
  require(fs::exists(toml_path), "{}: no such file", toml_path.string());
  return experiment_from_json(load_toml_as_json(toml_path), toml_path.string());
}

bool uses_clinician(const ExperimentConfig& config, const std::string& env) {
  return config.data.empty() && config.expert_path(env) == kClinicianExpert;
}

bool uses_hand_crafted_expert(const ExperimentConfig& config, const std::string& env) {
  return config.data.empty() && config.expert_path(env) == kHandCraftedExpert;
}

void check_experts_exist(const ExperimentConfig& config) {
  if (!config.data.empty()) return;  // no simulator, no expert
  for (const std::string& env : config.envs) {
    const std::string path = config.expert_path(env);
    if (uses_clinician(config, env) || uses_hand_crafted_expert(config, env)) continue;
    require(fs::exists(path),
            "{}: expert model {} for {} not found (run from the repository root, or set "
            "experts_dir or [experts])",
            config.source, path, env);
  }
}

fs::path Cell::relative_dir() const {
  const std::string leaf = variant.empty() ? method : method + "@" + variant;
  return fs::path(env) / std::to_string(n) / leaf / fmt::format("seed-{}", seed);
}

std::vector<std::string> ExperimentConfig::variants_of(const std::string& method) const {
  std::vector<std::string> names;
  for (const auto& [name, override_table] : variants) {
    auto it = variant_methods.find(name);
    if (it == variant_methods.end() ||
        std::find(it->second.begin(), it->second.end(), method) != it->second.end()) {
      names.push_back(name);
    }
  }
  if (names.empty()) names.push_back("");  // no variant applies: one cell without one
  return names;
}

std::vector<Cell> expand_grid(const ExperimentConfig& config) {
  std::vector<Cell> cells;
  for (const std::string& env : config.envs) {
    for (int n : config.sizes) {
      for (const std::string& method : config.methods) {
        for (const std::string& variant : config.variants_of(method)) {
          for (uint64_t seed : config.seeds) {
            cells.push_back({static_cast<int>(cells.size()), env, n, method, seed, variant});
          }
        }
      }
    }
  }
  return cells;
}

IrlConfig cell_irl_config(const ExperimentConfig& config, const Cell& cell) {
  json table = config.irl;
  std::string where = config.source + ": irl";
  if (!cell.variant.empty()) {
    auto it = config.variants.find(cell.variant);
    require(it != config.variants.end(), "{}: no variant '{}'", config.source, cell.variant);
    table.merge_patch(it->second);
    where = config.source + ": variants." + cell.variant;
  }
  IrlConfig c = irl_config_from_json(table, where);
  c.method = cell.method;
  c.seed = cell.seed;
  if (c.online_selection.every > 0) {
    // Each trial selects on start states of its own block (the start-state rule, experiment.h).
    require(c.online_selection.end_seed == 0,
            "{}: online_selection.end_seed: set per cell by the grid (start_seed + {})", where,
            kOnlineSelectionSeeds);
    require(c.online_selection.start_seed < kTrialSeedStride,
            "{}: online_selection.start_seed: must be < {} (an offset in the trial's seed block), "
            "got {}",
            where, kTrialSeedStride, c.online_selection.start_seed);
    c.online_selection.start_seed += block_seed(cell.seed);
    c.online_selection.end_seed = c.online_selection.start_seed + kOnlineSelectionSeeds;
  }
  c.quiet = true;  // each run's log is in its directory; the grid prints one progress line
  return c;
}

il::GmmilSettings cell_gmmil_settings(const ExperimentConfig& config, const Cell& cell) {
  il::GmmilSettings s =
      settings_from_json<il::GmmilSettings>(config.gmmil, config.source + ": gmmil");
  s.seed = cell.seed;
  s.quiet = true;  // each run's log is in its directory; the grid prints one progress line
  return s;
}

fs::path demos_path(const fs::path& out, const std::string& env, uint64_t seed) {
  return out / "demos" / env / fmt::format("seed-{}.h5", seed);
}

fs::path heldout_path(const fs::path& out, const std::string& env, uint64_t seed) {
  return out / "demos" / env / fmt::format("seed-{}-heldout.h5", seed);
}

void prepare_demos(const ExperimentConfig& config, const fs::path& out, const std::string& env,
                   uint64_t seed) {
  const int needed = max_size(config);
  const json rule = demo_rule(config, env, seed);
  const fs::path meta = meta_path(out, env, seed);
  const bool clinician = uses_clinician(config, env);  // no held-out recording
  if (fs::exists(meta) && fs::exists(demos_path(out, env, seed)) &&
      (clinician || fs::exists(heldout_path(out, env, seed)))) {
    try {
      json m = json::parse(read_text_file(meta));
      const json was = m.value("rule", json());
      // The message's file name is read only where there is one: a recording's rule has no
      // "files" (operator[] on a const json with a missing key is undefined behaviour).
      if (rule.contains("files") && was.is_object() &&
          was.value("files", std::string()) == rule.at("files").get<std::string>() &&
          was.value("file_fingerprint", std::string()) != rule.at("file_fingerprint")) {
        fail(
            "{}: demos.files: {} changed since this grid directory copied it (cells may have "
            "run on the old episodes); use another --out",
            config.source, rule.at("files").get<std::string>());
      }
      // Episode k always starts from the same seed, so a longer cache holds the shorter one.
      if (m.value("rule", json()) == rule && m.value("episodes", 0) >= needed) return;
    } catch (const json::exception&) {
      // unreadable: record again
    }
  }
  auto sim = make_env(env);
  // [demos] files: the trial's prepared episodes instead of a recording (checked against the env).
  auto prepared = [&]() {
    const fs::path file = prepared_demos_path(config.demos, env, seed);
    require(fs::exists(file), "{}: demos.files: {} (for {}, trial {}) not found", config.source,
            file.string(), env, seed);
    Dataset d = load_dataset(file);
    const EnvSpec& spec = sim->spec();
    require(d.env_id.empty() || d.env_id == env, "{}: demos.files: {} holds {} episodes, not {}",
            config.source, file.string(), d.env_id, env);
    require(d.obs_dim() == spec.obs_dim && d.action_space() == spec.action_space,
            "{}: demos.files: {} has {} observations and actions {}; {} has {} and {}",
            config.source, file.string(), d.obs_dim(), d.action_space().describe(), env,
            spec.obs_dim, spec.action_space.describe());
    require(d.num_episodes() >= needed,
            "{}: demos.files: {} has {} episodes; the grid's largest size needs {}", config.source,
            file.string(), d.num_episodes(), needed);
    return d;
  };
  RolloutSettings rs;  // greedy expert
  rs.episodes = needed;
  rs.seed = rule["demo_start_seed"].get<uint64_t>();
  // The metadata last: its presence (with this rule) marks a complete cache.
  auto write_meta = [&](const Dataset& demos, int attempts = 0) {
    json m = {{"rule", rule},
              {"episodes", needed},
              {"transitions", demos.num_transitions()},
              {"mean_return", summarize_returns(demos.episode_returns(), {}).mean}};
    if (attempts > 0) m["attempts"] = attempts;  // episodes run to keep `episodes` (min_return)
    write_text_atomically(meta, m.dump(2));
  };
  if (clinician) {
    // As `batchirl demos --policy clinician --seed <demo_start_seed>`: the clinician samples its
    // actions from its own stream and acts on the full state; the cohort records observations.
    rs.stochastic = true;
    rs.action_seed = rs.seed + kSepsisClinicianActionSeedOffset;
    Dataset demos = collect_episodes(*sim, *make_sepsis_clinician(), rs, PolicyInput::kState);
    save_dataset(demos_path(out, env, seed), demos);
    write_meta(demos);
    return;
  }
  if (uses_hand_crafted_expert(config, env)) {
    // As `batchirl demos --policy expert`: the expert acts on the true state; episode k starts
    // from reset(start seed + k), as every recording does.
    const Dataset demos =
        config.demos.files.empty() ? il::hypercube_expert_demos(env, needed, rs.seed) : prepared();
    const Dataset heldout = il::hypercube_expert_demos(env, config.demos.heldout_episodes,
                                                       rule["heldout_start_seed"].get<uint64_t>());
    save_dataset(demos_path(out, env, seed), demos);
    save_dataset(heldout_path(out, env, seed), heldout);
    write_meta(demos);
    return;
  }
  std::shared_ptr<const Policy> expert = load_policy_file(config.expert_path(env));
  if (config.demos.policy == "softmax") {
    auto q = std::dynamic_pointer_cast<const rl::QPolicy>(expert);
    require(q != nullptr,
            "{}: demos.policy softmax samples softmax(Q/tau) from a Q-network; {} is a {} policy",
            config.source, config.expert_path(env), expert->name());
    expert = std::make_shared<rl::SoftmaxQPolicy>(q, config.demos.tau);
    rs.stochastic = true;
    rs.action_seed = rs.seed + rl::kSoftmaxActionSeedOffset;
  }
  Dataset demos;
  int attempts = needed;
  if (!config.demos.files.empty()) {
    demos = prepared();
  } else if (std::isnan(config.demos.min_return)) {
    demos = collect_episodes(*sim, *expert, rs);
  } else {
    attempts = needed * kMinReturnAttempts;
    FilteredEpisodes kept =
        collect_episodes_with_return(*sim, *expert, rs, config.demos.min_return, attempts);
    require(kept.data.num_episodes() == needed,
            "{}: demos.min_return {}: only {} of {} {} episodes (reset seeds {}..{}) had a return "
            ">= {}; {} are needed",
            config.source, config.demos.min_return, kept.data.num_episodes(), kept.attempts, env,
            rs.seed, rs.seed + static_cast<uint64_t>(kept.attempts) - 1, config.demos.min_return,
            needed);
    demos = std::move(kept.data);
    attempts = kept.attempts;
  }
  rs.episodes = config.demos.heldout_episodes;
  rs.seed = rule["heldout_start_seed"].get<uint64_t>();
  rs.action_seed = rs.seed + rl::kSoftmaxActionSeedOffset;  // used by a softmax expert only
  Dataset heldout = collect_episodes(*sim, *expert, rs);
  save_dataset(demos_path(out, env, seed), demos);
  save_dataset(heldout_path(out, env, seed), heldout);
  write_meta(demos, std::isnan(config.demos.min_return) ? 0 : attempts);
}

// A killed grid leaves the temporary directories of the cells it was running
// (".seed-<k>.partial.<pid>" beside where they would land). Under the grid's lock no other
// process writes there, so they are removed before any cell runs again.
void remove_partial_cells(const ExperimentConfig& config, const fs::path& out) {
  std::set<fs::path> parents;
  for (const Cell& c : expand_grid(config)) parents.insert((out / c.relative_dir()).parent_path());
  for (const fs::path& parent : parents) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(parent, ec)) {
      const std::string name = e.path().filename().string();
      if (name.starts_with(".") && name.find(".partial.") != std::string::npos)
        fs::remove_all(e.path(), ec);
    }
  }
}

CellStatus cell_status(const ExperimentConfig& config, const fs::path& out, const Cell& cell) {
  const fs::path dir = out / cell.relative_dir();
  if (!fs::exists(dir / "eval.json")) return {};
  json recorded;
  if (cell.method == kGmmilMethod) {
    json now;
    try {
      recorded = settings_to_json(il::load_gmmil_config(dir / "config.toml"));
      now =
          settings_to_json(il::gmmil_settings_as_run(cell_gmmil_settings(config, cell), cell.env));
    } catch (const Error& e) {
      return {CellState::kStale, e.what()};
    }
    // As text: a NaN setting (TRPO's target_return, "none") never equals itself as a number.
    if (recorded.dump() == now.dump()) return {CellState::kDone, ""};
    const json patch = json::diff(json::parse(recorded.dump()), json::parse(now.dump()));
    return {CellState::kStale, patch.empty() ? std::string("?") : patch[0].value("path", "?")};
  }
  try {
    IrlConfig before = load_irl_config(dir / "config.toml");
    before.quiet = true;  // as the grid runs every cell
    recorded = to_json_value(before);
  } catch (const Error& e) {
    return {CellState::kStale, e.what()};
  }
  json now = to_json_value(irl_settings_as_run(cell_irl_config(config, cell)));
  // Of the methods' own tables only this cell's counts: a method reads no other's
  // (MethodContext::own_table), so another method's default or [irl.<table>] changing leaves
  // this cell done. The shared tables (tril, dsfn, dqn, al, ...) always count.
  for (const std::string& name : method_names()) {
    const MethodSpec& m = find_method(name);
    if (name == cell.method || !m.settings) continue;
    recorded.erase(m.settings->table);
    now.erase(m.settings->table);
  }
  if (recorded == now) return {CellState::kDone, ""};
  const json patch = json::diff(recorded, now);
  return {CellState::kStale, patch.empty() ? std::string("?") : patch[0].value("path", "?")};
}

bool cell_done(const ExperimentConfig& config, const fs::path& out, const Cell& cell) {
  return cell_status(config, out, cell).state == CellState::kDone;
}

// The [ope] column of one cell: each estimator's estimate and interval (exp/ope.h run_ope), or
// {"error": why} where it cannot run (WIS without a π0 in the run directory).
json cell_ope(const ExperimentConfig& config, const fs::path& run_dir, const Cell& cell,
              const fs::path& data, bool test_patients, const json& truth) {
  json out = json::object();
  for (const std::string& est : config.ope.estimators) {
    OpeRunOptions o;
    o.data = data;
    o.run_dir = run_dir;
    o.method = est;
    o.reward = "recorded";
    o.episodes = test_patients ? "test" : "all";
    o.seed = block_seed(cell.seed) + config.ope.seed;
    o.fqe.iterations = config.ope.iterations;
    try {
      const json all = run_ope(o);
      const json& r = all.at(est);
      json kept = {{"data", test_patients ? "test patients" : "held-out expert episodes"}};
      for (const char* key : {"estimate", "ci_low", "ci_high", "ess", "gamma", "episodes"})
        if (r.contains(key)) kept[key] = r.at(key);
      // The batch's coverage of the policy's actions (eval/ope.h action_support).
      for (const char* key : {"support_share", "logged_action_share", "behaviour_supported_share"})
        kept[key] = all.at("support").at(key);
      // The truth where the grid knows it (simulator rollouts, the sepsis MDP's exact value).
      kept["truth"] = truth;
      kept["error"] = truth.is_number() && kept.value("estimate", json()).is_number()
                          ? json(kept["estimate"].get<double>() - truth.get<double>())
                          : json(nullptr);
      out[est] = kept;
    } catch (const Error& e) {
      out[est] = {{"error", e.what()}};
    }
  }
  return out;
}

// Table 5.4.1's metric from the cell's own evaluation rollouts: an episode lasts until the goal
// or the time limit, so its length is its time to goal (the limit where never reached, as
// il/hypercube.h counts it), and the expert's are on the same start states.
json time_to_goal_json(const EvalResult& r) {
  const int limit = HypercubeNav::kMaxEpisodeSteps;
  const il::TimeToGoal policy = il::summarize_time_to_goal(r.policy.lengths, limit);
  const double expert_steps = il::summarize_time_to_goal(r.expert->lengths, limit).mean_steps;
  return {{"mean_steps", policy.mean_steps},
          {"expert_mean_steps", expert_steps},
          {"random_mean_steps", il::summarize_time_to_goal(r.random.lengths, limit).mean_steps},
          {"normalized", normalized_time_to_goal(policy.mean_steps, expert_steps)},
          {"reached_fraction", policy.reached_fraction}};
}

// The true return of every policy π_i of an apprenticeship loop (result.json "history"), rolled
// out after the run on the cell's evaluation start states, for the report only: the loop never
// saw a simulator. Normalised against the expert and random returns of the cell's evaluation
// (same starts). The uniform π0 (no policy file) is rolled out as RandomPolicy. Empty without a
// history (methods without a loop).
json iteration_returns(Env& sim, const fs::path& run_dir, const EvalResult& cell_eval,
                       const Dataset& heldout, const EvalSettings& eval) {
  const json result = json::parse(read_text_file(run_dir / "result.json"));
  json rows = json::array();
  if (!result.contains("history") || !result["history"].is_array()) return rows;
  const int chosen = result.value("chosen", 0);
  for (const json& h : result["history"]) {
    const std::string file =
        h.value("policy", json("")).is_string() ? h.value("policy", std::string()) : std::string();
    const std::shared_ptr<const Policy> pi =
        file.empty() ? std::make_shared<RandomPolicy>(sim.spec().obs_dim, sim.spec().num_actions)
                     : load_policy_file(run_dir / file);
    const ReturnStats ret = rollout_returns(sim, *pi, eval_rollout_settings(*pi, eval));
    json row = {{"iteration", h.value("iteration", 0)},
                {"policy", file.empty() ? std::string("uniform") : file},
                {"chosen", h.value("iteration", 0) == chosen},
                {"mean_return", ret.mean}};
    row["normalized_return"] =
        cell_eval.expert && cell_eval.expert->mean > cell_eval.random.mean
            ? json(normalized_return(ret.mean, cell_eval.random.mean, cell_eval.expert->mean))
            : json(nullptr);
    const std::optional<double> top1 = top_k_match(*pi, heldout, 1);
    row["test_top1"] = top1 ? json(*top1) : json(nullptr);
    rows.push_back(row);
  }
  return rows;
}

json run_cell(const ExperimentConfig& config, const fs::path& out, const Cell& cell) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path final_dir = out / cell.relative_dir();
  const fs::path tmp = final_dir.parent_path() /
                       fmt::format(".{}.partial.{}", final_dir.filename().string(), ::getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    const IrlConfig irl = cell_irl_config(config, cell);
    const bool from_file = !config.data.empty();
    const fs::path demo_file =
        from_file ? fs::path(config.data) : demos_path(out, cell.env, cell.seed);
    const Dataset all = load_dataset(demo_file);
    require(all.num_episodes() >= cell.n, "{}: {} episodes, the cell needs {}", demo_file.string(),
            all.num_episodes(), cell.n);
    // [demos] subsample: every k-th step of the cell's whole episodes, from subsample_offset (a
    // prepared --data file is used as it is).
    Dataset kept = from_file || config.demos.subsample == 1
                       ? all.first_n_episodes(cell.n)
                       : subsample_episodes(all.first_n_episodes(cell.n), config.demos.subsample,
                                            config.demos.subsample_offset);
    // [demos] keep_next = false: (s, a)-only cells (the recording keeps its s').
    const Dataset data =
        config.demos.keep_next ? std::move(kept) : without_next_observations(std::move(kept));
    const bool gmmil = cell.method == kGmmilMethod;
    IrlRunSummary s;
    json irl_summary;
    json result;  // the batch run's result.json (gmmil cells write none of that kind)
    if (gmmil) {
      // Learns in the simulator (no split, no loop): every demonstration episode is expert data.
      const il::GmmilRunSummary g =
          il::run_gmmil(cell.env, data, demo_file.string(), cell_gmmil_settings(config, cell), tmp);
      irl_summary = {{"stop_reason", "n/a"},
                     {"iterations", 0},
                     {"chosen", 0},
                     {"validation_top1", nullptr},
                     {"validation_top3", nullptr},
                     {"gmmil_iterations", g.iterations},
                     {"final_mmd2", g.final_mmd2}};
    } else {
      s = run_irl(data, demo_file.string(), irl, tmp);
      auto or_null = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
      irl_summary = {{"stop_reason", s.stop_reason},
                     {"iterations", s.iterations},
                     {"chosen", s.chosen},
                     {"validation_top1", or_null(s.validation_top1)},
                     {"validation_top3", or_null(s.validation_top3)}};
      if (s.validation_action_mse) irl_summary["validation_action_mse"] = *s.validation_action_mse;
      // bc's and tril's training record (returned_untrained names a fallback; exp/report.cc
      // counts it).
      result = json::parse(read_text_file(tmp / "result.json"));
      for (const char* key : {"bc", "tril"})
        if (cell.method == key && result.contains(key)) irl_summary[key] = result[key];
    }
    const double train_seconds = seconds_since(t0);

    if (from_file || uses_clinician(config, cell.env)) {
      // Patient cells (never gmmil: the grid refuses it there): action match on the test patients
      // the run held out; no rollouts.
      auto or_null = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
      json e = {
          {"env", cell.env},
          {"n", cell.n},
          {"method", cell.method},
          {"seed", cell.seed},
          // Relative to the grid directory (a recorded cohort) or as given (--data).
          {"demos", from_file ? demo_file.string() : demo_file.lexically_relative(out).string()},
          {"demo_episodes", data.num_episodes()},
          {"demo_transitions", data.num_transitions()},
          {"test_patients", result.at("test_episodes").size()},
          {"test_top1", or_null(s.test_top1)},
          {"test_top3", or_null(s.test_top3)},
          {"mean_return", nullptr},
          {"std_return", nullptr},
          {"normalized_return", nullptr},
          {"expert_return", nullptr},
          {"random_return", nullptr},
          {"irl", irl_summary},
          {"train_seconds", train_seconds}};
      if (!from_file) {
        // Where the truth is known: exact values of the returned policy, and of value iteration
        // on the learned reward (and on a random unit w, the control) in the true MDP.
        auto policy = load_run_policy(tmp);
        json sepsis = sepsis_true_values_json(*policy);
        if (method_learns_reward(cell.method)) {
          const sepsis::SepsisMdp mdp;
          const RunReward reward = load_run_reward(tmp, cell.env);
          const double gamma = irl.dqn.gamma;
          sepsis.update(
              sepsis_transfer_values_json(mdp, sepsis_reward_table(*reward.phi, reward.w), gamma));
          // The seed `batchirl transfer --reward random --seed <trial's transfer seed>` uses.
          const Eigen::VectorXd w_random = random_unit_weights(
              reward.phi->dim(), block_seed(cell.seed) + config.transfer.seed + 424242ULL);
          const json control =
              sepsis_transfer_values_json(mdp, sepsis_reward_table(*reward.phi, w_random), gamma);
          for (const char* k : {"transfer_value_gamma_0.99", "transfer_value_gamma_1",
                                "transfer_death", "transfer_discharge"}) {
            sepsis[std::string("random_w_") + k] = control.at(k);
          }
        }
        e["sepsis"] = sepsis;
      }
      if (!config.ope.estimators.empty()) {
        const json truth = e.contains("sepsis") ? e["sepsis"].at("true_value_gamma_0.99") : json();
        e["ope"] = cell_ope(config, tmp, cell, demo_file, true, truth);
      }
      if (!cell.variant.empty()) e["variant"] = cell.variant;
      e["seconds"] = seconds_since(t0);
      write_text_atomically(tmp / "eval.json", e.dump(2));
      fs::remove_all(final_dir);
      fs::rename(tmp, final_dir);
      return e;
    }

    // Simulator evaluation: the policy, the expert and a random policy on the same starts.
    auto sim = make_env(cell.env);
    auto policy = load_run_policy(tmp);
    EvalSettings eval;
    eval.episodes = config.eval.episodes;
    eval.seed = block_seed(cell.seed) + config.eval.seed;
    eval.gamma = cell_irl_config(config, cell).dqn.gamma;  // value error (Def. 2) at the run's γ
    const Dataset heldout = load_dataset(heldout_path(out, cell.env, cell.seed));
    const bool hand_crafted = uses_hand_crafted_expert(config, cell.env);
    eval.expert_acts_on_state = hand_crafted;
    const std::shared_ptr<const Policy> expert =
        hand_crafted ? il::hypercube_expert_policy(cell.env)
                     : load_policy_file(config.expert_path(cell.env));
    const EvalResult r = evaluate(*sim, *policy, expert.get(), &heldout, eval);

    // Reward transfer: what the learned reward (and its controls) teach an online learner.
    json transfer = json::object();
    if (!config.transfer.rewards.empty() && method_learns_reward(cell.method)) {
      for (const std::string& kind : config.transfer.rewards) {
        TransferRunOptions o;
        o.env_id = cell.env;
        o.run_dir = tmp;
        o.reward = kind;
        o.dqn = rl::expert_preset(cell.env);
        if (config.transfer.steps > 0) o.dqn.max_steps = config.transfer.steps;
        o.dqn.quiet = true;
        o.episodes = config.transfer.episodes;
        o.seed = block_seed(cell.seed) + config.transfer.seed;
        o.expert = config.expert_path(cell.env);
        const json t = run_transfer(o);
        json kept = json::object();
        for (const char* key : {"mean_return", "std_return", "normalized_return", "expert_return",
                                "random_return", "reward_scale", "steps", "seed", "seconds"}) {
          kept[key] = t.value(key, json(nullptr));
        }
        transfer[kind] = kept;
      }
    }

    json e = to_json(r);
    if (!gmmil) {
      const json iterations = iteration_returns(*sim, tmp, r, heldout, eval);
      if (!iterations.empty()) e["iterations"] = iterations;
    }
    if (il::is_hypercube_env(cell.env)) e["time_to_goal"] = time_to_goal_json(r);
    e.update(json{{"env", cell.env},
                  {"n", cell.n},
                  {"method", cell.method},
                  {"seed", cell.seed},
                  // Relative to the grid directory, so that results carry no machine paths.
                  {"demos", demo_file.lexically_relative(out).string()},
                  {"demo_episodes", data.num_episodes()},
                  {"demo_transitions", data.num_transitions()},
                  {"eval_episodes", eval.episodes},
                  {"eval_seed", eval.seed},
                  {"heldout_episodes", heldout.num_episodes()},
                  {"irl", irl_summary},
                  {"train_seconds", train_seconds}});
    if (!cell.variant.empty()) e["variant"] = cell.variant;
    if (!transfer.empty()) e["transfer"] = transfer;
    if (!config.ope.estimators.empty()) {
      e["ope"] = cell_ope(config, tmp, cell, heldout_path(out, cell.env, cell.seed), false,
                          r.discounted ? json(r.discounted->policy.mean) : json());
    }
    e["seconds"] = seconds_since(t0);
    write_text_atomically(tmp / "eval.json", e.dump(2));
    // Replace any leftover (a cell directory whose eval.json was deleted) in one rename.
    fs::remove_all(final_dir);
    fs::rename(tmp, final_dir);
    return e;
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

ExperimentResult run_experiment(const ExperimentConfig& config, const ExperimentOptions& options,
                                Cluster& cluster) {
  const auto t0 = std::chrono::steady_clock::now();
  ExperimentResult result;
  result.out = !options.out.empty()  ? options.out
               : !config.out.empty() ? fs::path(config.out)
                                     : fs::path("runs") / fs::path(config.source).stem();
  const fs::path& out = result.out;
  require(options.jobs >= 1, "experiment: --jobs must be at least 1, got {}", options.jobs);
  require(!cluster.is_mpi() || options.jobs == 1,
          "experiment: --jobs {} under mpirun: use more ranks (mpirun -n K) instead", options.jobs);
  check_experts_exist(config);
  const int rank = cluster.rank(), size = cluster.size();
  // One job per grid directory (core/dir_lock.h): rank 0 holds the lock for the job, its local
  // workers and the other ranks run under it.
  std::optional<DirLock> lock;
  if (rank == 0) {
    lock.emplace(out, "experiment --out");
    record_experiment(config, out);
    remove_partial_cells(config, out);
  }
  cluster.barrier();

  // 1. Expert demonstrations per (env, seed), shared by every size and method.
  std::vector<std::pair<std::string, uint64_t>> pairs, my_pairs;
  for (const std::string& env : config.envs) {
    if (!config.data.empty()) break;  // a prepared dataset: nothing to record
    for (uint64_t seed : config.seeds) pairs.emplace_back(env, seed);
  }
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (static_cast<int>(i % size) == rank) my_pairs.push_back(pairs[i]);
  }
  const int demo_failures = run_tasks(static_cast<int>(my_pairs.size()), options.jobs, [&](int i) {
    prepare_demos(config, out, my_pairs[i].first, my_pairs[i].second);
    return true;
  });
  require(demo_failures == 0,
          "experiment: recording demonstrations failed for {} (env, seed) pairs", demo_failures);
  cluster.barrier();

  // 2. This rank's cells (index % size == rank) that are not done yet.
  const std::vector<Cell> cells = expand_grid(config);
  result.cells = static_cast<int>(cells.size());
  std::vector<Cell> todo;
  int stale = 0;
  for (const Cell& c : cells) {
    if (static_cast<int>(c.index % size) != rank) continue;
    const CellStatus st = cell_status(config, out, c);
    if (st.state == CellState::kDone) {
      ++result.skipped;
      continue;
    }
    if (st.state == CellState::kStale && stale++ == 0) {  // a warning: printed when quiet too
      fmt::print(stderr, "experiment: {} was made with other settings ({}); running it again\n",
                 c.relative_dir().string(), st.differs);
    }
    todo.push_back(c);
  }
  if (stale > 1)
    fmt::print(stderr, "experiment: {} finished cells in all are stale and run again\n", stale);
  const std::string label =
      size > 1 ? fmt::format("experiment rank {}/{}", rank, size) : std::string("experiment");
  Progress progress(label, todo.size(), options.quiet, 0.0);
  int finished = 0, failed_here = 0;
  run_tasks(
      static_cast<int>(todo.size()), options.jobs,
      [&](int i) {
        run_cell(config, out, todo[i]);
        return true;
      },
      [&](int i, bool ok) {
        ++finished;
        if (!ok) {
          ++failed_here;
          std::fprintf(stderr, "batchirl: cell %s failed\n",
                       todo[i].relative_dir().string().c_str());
        }
        progress.update(
            finished, fmt::format("{:.1f}s/cell, last {}{}", progress.elapsed_seconds() / finished,
                                  todo[i].relative_dir().string(),
                                  failed_here ? fmt::format(", {} failed", failed_here) : ""));
      });
  if (!todo.empty()) progress.finish(fmt::format("{} skipped (done before)", result.skipped));
  result.ran = finished - failed_here;
  cluster.barrier();

  // 3. Every rank sees the same files now: count what is missing; rank 0 writes the report.
  for (const Cell& c : cells) result.failed += cell_done(config, out, c) ? 0 : 1;
  if (rank == 0 && options.report) write_report(out);
  result.seconds = seconds_since(t0);
  require(result.failed == 0,
          "experiment: {} of {} cells failed (messages above); run the same command again to retry "
          "them",
          result.failed, result.cells);
  return result;
}

}  // namespace batchirl
