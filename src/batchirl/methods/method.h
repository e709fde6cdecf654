// The method registry: every batch method (bc, tril, tril+dsfn, lstd-mu, scirl, random, and each
// later one) is one header/source/test trio in methods/ that registers itself here with its name,
// its settings and its run function. The pipeline (exp/irl_pipeline.h), the CLI's --method, the
// experiment grids and load_policy_file all read this one table, so adding a method touches no
// other file (docs/adding-a-method.md).
//
// A method sees the run through MethodContext (the dataset less its test episodes, its
// train/validation split, the run's settings, the run directory and log) and returns a
// MethodResult (the final policy, how a run directory names it, and what it adds to result.json).
// It must not create an environment, nor read the file at data_path (for messages only: it holds
// the test episodes too); the one exception is MethodContext::online, which a run has only when
// it asks for online selection.
#pragma once

#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/data/dataset.h"
#include "batchirl/data/split.h"
#include "batchirl/methods/run_settings.h"
#include "batchirl/rl/policy.h"

namespace batchirl {

// Appends one line to the run's log.txt and, unless quiet, to stderr.
class RunLog {
 public:
  RunLog(const std::filesystem::path& path, bool quiet)
      : out_(path, std::ios::app), quiet_(quiet) {}
  template <typename... Args>
  void operator()(fmt::format_string<Args...> format, Args&&... args) {
    write(fmt::format(format, std::forward<Args>(args)...));
  }
  void write(const std::string& line);

 private:
  std::ofstream out_;
  bool quiet_;
};

// Online selection's simulator (IrlConfig::online_selection; not batch): the mean return of a
// policy over `episodes` greedy rollouts, fresh start states on every call, and the env steps
// they took. run_irl makes one only when the run asks for online selection.
struct OnlineScore {
  double mean_return = 0;
  int64_t env_steps = 0;
};
using OnlineScorer = std::function<OnlineScore(const Policy& policy, int episodes)>;

struct MethodContext {
  const Dataset& data;           // the dataset less its test episodes (train ∪ validation)
  const std::string& data_path;  // as given, for messages only (never to be read)
  const Split& split;            // train / validation episodes; test is always empty
  const IrlConfig& config;       // the run's settings, as recorded in config.toml
  const std::filesystem::path& out_dir;  // the run directory (policies/ exists)
  RunLog& log;
  bool resume = false;  // reuse what a killed run in out_dir finished (see methods/stages.h)
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  // Set only when config.online_selection.every > 0, for a method with
  // MethodSpec::online_selection: the one way a method may reach the simulator.
  const OnlineScorer* online = nullptr;

  double elapsed_seconds() const;  // since the run started
  // The method's own settings table (MethodSpec::settings), complete with defaults.
  const nlohmann::json& own_table() const;
};

struct MethodResult {
  std::shared_ptr<const Policy> final_policy;
  // result.json's "final_policy": {"kind": "file", "path": ...}, {"kind": "mixture", ...} or a
  // kind the method registers (MethodSpec::policy_records).
  nlohmann::json final_policy_record;
  std::string stop_reason = "n/a";  // the IRL loop's, or n/a for a method without a loop
  int chosen = 0;                   // index of the returned policy (-1 = mixture)
  int iterations = 0;               // IRL policies found (π_1..π_n)
  nlohmann::json extra = nlohmann::json::object();  // merged into result.json
};

// A method's own settings table, type-erased: its defaults and a binder that checks a table
// (unknown keys, types, validate) and returns it complete. Build it with method_settings<T>().
struct MethodSettingsTable {
  std::string table;  // TOML table name, e.g. "iq_learn"
  std::function<nlohmann::json()> defaults;
  std::function<nlohmann::json(const nlohmann::json&, const std::string& where)> bind;
};

template <typename T>
MethodSettingsTable method_settings(std::string table) {
  return {std::move(table), [] { return settings_to_json(T{}); },
          [](const nlohmann::json& j, const std::string& where) {
            return settings_to_json(settings_from_json<T>(j, where));
          }};
}

// Reads a policy back from a run directory, for a final_policy record kind a method writes.
using PolicyRecordLoader = std::function<std::shared_ptr<const Policy>(
    const nlohmann::json& record, const std::filesystem::path& run_dir, const std::string& where)>;
// Reads a policy file of a kind a method writes as JSON ({"kind": ...} at its top).
using PolicyFileLoader = std::function<std::shared_ptr<const Policy>(
    const nlohmann::json& file, const std::filesystem::path& path)>;

struct MethodSpec {
  std::string name{};     // --method value, e.g. "tril+dsfn"
  std::string summary{};  // one line for --help and docs
  // Discrete-action methods reject a Box dataset with a one-line error before any work.
  bool discrete_only = true;
  // False for a method that reads no s' (bc, edm, random): it runs on an (s, a)-only dataset
  // (Dataset::has_next_observations); the others reject one with a one-line error before any work.
  bool needs_next_observations = true;
  // True for a method that can select its checkpoint online ([online_selection], not batch; the
  // Q-network learners); a run asking it of another method is refused before any work.
  bool online_selection = false;
  std::optional<MethodSettingsTable> settings{};  // the method's own table, if any
  // Adjusts the settings as run (what config.toml records), e.g. bc records λ = 0; may be empty.
  std::function<void(IrlConfig&)> configure{};
  // Checks that need the dataset but no training (e.g. an env id a basis must know); may be empty.
  std::function<void(const IrlConfig&, const Dataset&, const std::string& data_path)> check{};
  std::function<MethodResult(const MethodContext&)> run{};
  std::map<std::string, PolicyRecordLoader> policy_records{};  // final_policy kinds
  std::map<std::string, PolicyFileLoader> policy_files{};      // JSON policy file kinds
};

// Adds a method to the table (from a static initializer in the method's .cc); Error if the name
// is taken. Returns true so it can initialise a namespace-scope constant.
bool register_method(MethodSpec spec);
// The method of that name; Error naming the known methods otherwise.
const MethodSpec& find_method(const std::string& name);
// Every registered name, sorted.
std::vector<std::string> method_names();
// "a, b or c", for messages and --help.
std::string method_names_text();
// The methods that run on (s, a)-only data ("bc, edm and random"), for messages.
std::string methods_without_next_observations_text();
// The methods that can select online ("avril, bc, edm, ..."), for messages.
std::string methods_with_online_selection_text();

// Binds table `table` of a run configuration through the method that declared it.
nlohmann::json bind_method_table(const std::string& table, const nlohmann::json& value,
                                 const std::string& where);

// Any policy file batchirl writes: a model file (TRIL/BC, a TRPO policy, or a Q-network,
// support-constrained when its metadata names a behaviour model), or a JSON policy of a kind a
// method registered.
std::shared_ptr<const Policy> load_policy_file(const std::filesystem::path& path);
// The policy a finished run directory returns (result.json's "final_policy").
std::shared_ptr<const Policy> load_run_policy(const std::filesystem::path& run_dir);

}  // namespace batchirl
