#include "batchirl/methods/method.h"

#include <algorithm>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/il/tril.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/rl/gaussian_policy.h"
#include "batchirl/rl/offline_dqn.h"
#include "batchirl/rl/q_policy.h"
#include "batchirl/rl/trpo_policy.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Function-local so that registration from other translation units' static initialisers is
// safe whatever their order.
std::vector<MethodSpec>& table() {
  static std::vector<MethodSpec> methods;
  return methods;
}

json parse_json_file(const fs::path& path) {
  try {
    return json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    fail("{}: not valid JSON: {}", path.string(), e.what());
  }
}

}  // namespace

void RunLog::write(const std::string& line) {
  out_ << line << "\n";
  out_.flush();
  if (!quiet_) fmt::print(stderr, "{}\n", line);
}

double MethodContext::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

const json& MethodContext::own_table() const {
  static const json empty = json::object();
  const MethodSpec& spec = find_method(config.method);
  if (!spec.settings || !config.method_tables.contains(spec.settings->table)) return empty;
  return config.method_tables.at(spec.settings->table);
}

bool register_method(MethodSpec spec) {
  require(!spec.name.empty() && spec.run, "register_method: a method needs a name and a run");
  for (const MethodSpec& m : table())
    require(m.name != spec.name, "register_method: '{}' is registered twice", spec.name);
  table().push_back(std::move(spec));
  return true;
}

const MethodSpec& find_method(const std::string& name) {
  for (const MethodSpec& m : table())
    if (m.name == name) return m;
  fail("method: unknown method '{}' (expected {})", name, method_names_text());
}

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const MethodSpec& m : table()) names.push_back(m.name);
  std::sort(names.begin(), names.end());
  return names;
}

namespace {
std::string joined(const std::vector<std::string>& names, const char* last) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? last : ", ";
    out += names[i];
  }
  return out;
}
}  // namespace

std::string method_names_text() { return joined(method_names(), " or "); }

std::string methods_without_next_observations_text() {
  std::vector<std::string> names;
  for (const std::string& n : method_names())
    if (!find_method(n).needs_next_observations) names.push_back(n);
  return joined(names, " and ");
}

std::string methods_with_online_selection_text() {
  std::vector<std::string> names;
  for (const std::string& n : method_names())
    if (find_method(n).online_selection) names.push_back(n);
  return joined(names, " and ");
}

json default_method_tables() {
  json tables = json::object();
  for (const MethodSpec& m : table())
    if (m.settings) tables[m.settings->table] = m.settings->defaults();
  return tables;
}

json bind_method_table(const std::string& name, const json& value, const std::string& where) {
  for (const MethodSpec& m : table())
    if (m.settings && m.settings->table == name)
      return m.settings->bind(value,
                              where + (where.find(':') == std::string::npos ? ": " : ".") + name);
  fail("{}: unknown key '{}'", where, name);
}

namespace {

// A support-constrained policy names its behaviour model, which may name its own: `chain` holds
// the files being loaded, so a file naming itself or a cycle is an Error, not a stack overflow.
constexpr std::size_t kMaxBehaviorChain = 8;

std::shared_ptr<const Policy> load_policy_chain(const fs::path& path,
                                                std::vector<fs::path>& chain) {
  std::error_code ec;
  fs::path key = fs::weakly_canonical(path, ec);
  if (ec) key = path.lexically_normal();
  for (const fs::path& seen : chain)
    require(seen != key, "{}: metadata: behavior: names a model already in its own chain ({})",
            chain.back().string(), path.string());
  require(chain.size() < kMaxBehaviorChain,
          "{}: metadata: behavior: more than {} behaviour models in a chain", path.string(),
          kMaxBehaviorChain);
  chain.push_back(key);
  return reading_json(path.string(), [&]() -> std::shared_ptr<const Policy> {
    if (path.extension() == ".json") {
      const json j = parse_json_file(path);
      const std::string kind = j.is_object() ? j.value("kind", "") : "";
      for (const MethodSpec& m : table()) {
        auto it = m.policy_files.find(kind);
        if (it != m.policy_files.end()) return it->second(j, path);
      }
      fail("{}: kind: unknown policy kind '{}'", path.string(), kind);
    }
    nn::LoadedModel<float> loaded = nn::load_model<float>(path);
    std::string kind;
    json meta;
    try {
      meta = json::parse(loaded.extras.metadata);
      if (meta.is_object()) kind = meta.value("kind", "");
    } catch (const json::exception&) {
    }
    if (kind == "tril") return std::make_shared<il::TrilPolicy>(il::load_tril(path));
    // TRPO policies (GMMIL's, or trained on an env reward): categorical or Gaussian.
    if (kind == rl::kTrpoPolicyKind) return rl::load_trpo_policy(path);
    // A Gaussian policy written as such (bc on Box actions, il/continuous_bc.h).
    if (kind == "gaussian") {
      try {
        return std::make_shared<rl::GaussianPolicy>(std::move(loaded.network),
                                                    loaded.extras.normalizer);
      } catch (const Error& e) {
        fail("{}: {}", path.string(), e.what());
      }
    }
    if (kind == "dqn" && meta.contains("behavior")) {
      // An offline-DQN policy restricted to its behaviour model's support.
      require(meta["behavior"].is_string() && meta.value("bcq_threshold", 0.0) > 0,
              "{}: metadata: behavior / bcq_threshold malformed", path.string());
      auto behavior =
          load_policy_chain(path.parent_path() / meta["behavior"].get<std::string>(), chain);
      return std::make_shared<rl::SupportConstrainedPolicy>(rl::QPolicy::load(path), behavior,
                                                            meta.value("bcq_threshold", 0.0));
    }
    // Q-networks (experts, IRL policies) carry kind "dqn" or no kind at all.
    return rl::QPolicy::load(path);
  });
}

}  // namespace

std::shared_ptr<const Policy> load_policy_file(const fs::path& path) {
  std::vector<fs::path> chain;
  return load_policy_chain(path, chain);
}

std::shared_ptr<const Policy> load_run_policy(const fs::path& run_dir) {
  const fs::path result_path = run_dir / "result.json";
  require(fs::exists(result_path), "{}: no result.json (not a finished batchirl irl run)",
          run_dir.string());
  const json result = parse_json_file(result_path);
  const std::string where = result_path.string();
  require(
      result.is_object() && result.contains("final_policy") && result["final_policy"].is_object(),
      "{}: final_policy: missing", where);
  const json& fp = result["final_policy"];
  require(!fp.contains("kind") || fp["kind"].is_string(), "{}: final_policy.kind: not a string",
          where);
  // A field of the wrong type anywhere below is an Error naming the file, not nlohmann's text.
  return reading_json(where + ": final_policy", [&]() -> std::shared_ptr<const Policy> {
    const std::string kind = fp.value("kind", "");
    if (kind == "file") {
      require(fp.contains("path") && fp["path"].is_string(), "{}: final_policy.path: missing",
              where);
      return load_policy_file(run_dir / fp["path"].get<std::string>());
    }
    if (kind == "mixture") {
      std::vector<std::shared_ptr<const Policy>> components;
      try {
        for (const auto& p : fp.at("paths"))
          components.push_back(load_policy_file(run_dir / p.get<std::string>()));
        return std::make_shared<MixturePolicy>(components,
                                               fp.at("weights").get<std::vector<double>>());
      } catch (const json::exception&) {
        fail("{}: final_policy: paths / weights malformed", where);
      }
    }
    for (const MethodSpec& m : table()) {
      auto it = m.policy_records.find(kind);
      if (it != m.policy_records.end()) return it->second(fp, run_dir, where);
    }
    fail("{}: final_policy.kind: unknown '{}'", where, kind);
  });
}

}  // namespace batchirl
