#include "batchirl/methods/run_settings.h"

#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/methods/method.h"

namespace batchirl {

void validate(const BaselineConfig& b) {
  require(b.features == "basis" || b.features == "tril",
          "features: unknown value '{}' (expected basis or tril)", b.features);
  require(b.pi0 == "bc" || b.pi0 == "tril", "pi0: unknown value '{}' (expected bc or tril)", b.pi0);
}

rl::OfflineDqnSettings IrlConfig::default_offline_dqn() {
  rl::OfflineDqnSettings s;
  s.quiet = true;
  // Support constraint on TRIL's π0 (discrete BCQ's threshold 0.3): see
  // OfflineDqnSettings::bcq_threshold.
  s.bcq_threshold = 0.3;
  return s;
}

void validate(const OnlineSelectionSettings& s) {
  require(s.every >= 0, "every: must be >= 0 (0 = off), got {}", s.every);
  require(s.episodes >= 1, "episodes: must be >= 1, got {}", s.episodes);
  require(s.end_seed == 0 || s.end_seed >= s.start_seed + static_cast<uint64_t>(s.episodes),
          "end_seed: must be 0 (unbounded) or >= start_seed + episodes ({}), got {}",
          s.start_seed + static_cast<uint64_t>(s.episodes), s.end_seed);
}

void validate(const IrlConfig& c) {
  find_method(c.method);  // Error listing the registered methods
  require(c.train_fraction > 0 && c.train_fraction < 1, "train_fraction: must be in (0, 1), got {}",
          c.train_fraction);
  require(c.test_fraction >= 0 && c.test_fraction < 1, "test_fraction: must be in [0, 1), got {}",
          c.test_fraction);
  require(c.tril.lambda >= 0, "tril.lambda: must be >= 0, got {}", c.tril.lambda);
  // One discount per run: μ^π (DSFN or LSTD-μ), μ_E and the solver's Q must mean the same
  // horizon, or max-margin compares quantities of different problems.
  require(c.dsfn.gamma == c.dqn.gamma && c.dsfn.gamma == c.baseline.lstd.gamma,
          "gamma: dsfn.gamma {}, dqn.gamma {} and baseline.lstd.gamma {} must be equal (one "
          "discount per run)",
          c.dsfn.gamma, c.dqn.gamma, c.baseline.lstd.gamma);
  require(c.pi0 == "tril" || c.pi0 == "bc" || c.pi0 == "uniform",
          "pi0: unknown start '{}' (expected tril, bc or uniform)", c.pi0);
  require(!(c.pi0 == "uniform" && c.al.final_policy == FinalPolicy::kMixture),
          "pi0: the uniform start has no policy file and cannot be part of al.final_policy = "
          "\"mixture\"");
}

nlohmann::json to_json_value(const IrlConfig& c) {
  nlohmann::json j = settings_to_json(c);
  for (const auto& [table, value] : c.method_tables.items()) j[table] = value;
  return j;
}

IrlConfig irl_config_from_json(const nlohmann::json& j, const std::string& where) {
  require(j.is_object(), "{}: must be a table", where);
  IrlConfig c;
  nlohmann::json stage = nlohmann::json::object();
  // The run's own keys are the ones BATCHIRL_SETTINGS(IrlConfig, ...) writes; the rest must be
  // method tables known to the registry.
  static const nlohmann::json run_keys = settings_to_json(IrlConfig{});
  for (const auto& [key, value] : j.items()) {
    if (run_keys.contains(key)) {
      stage[key] = value;
    } else if (c.method_tables.contains(key)) {
      c.method_tables[key] = bind_method_table(key, value, where);
    } else {
      fail("{}: unknown key '{}'", where, key);
    }
  }
  // The stage tables bind themselves (core/settings.h): each names the bad key and its path.
  c = settings_from_json<IrlConfig>(stage, where, std::move(c));
  return c;
}

IrlConfig load_irl_config(const std::filesystem::path& toml_path) {
  return irl_config_from_json(load_toml_as_json(toml_path), toml_path.string());
}

}  // namespace batchirl
