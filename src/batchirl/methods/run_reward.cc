#include "batchirl/methods/run_reward.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/core/settings.h"
#include "batchirl/il/tril.h"
#include "batchirl/irl/basis_feature_map.h"
#include "batchirl/methods/baseline_features.h"
#include "batchirl/methods/lstd_mu_method.h"
#include "batchirl/methods/run_settings.h"
#include "batchirl/methods/scirl_method.h"
#include "batchirl/methods/tril_dsfn_method.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json read_json(const fs::path& path, const std::string& run) {
  require(fs::exists(path), "run {}: no {} (not a finished batchirl irl run)", run,
          path.filename().string());
  try {
    return json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    fail("{}: not valid JSON: {}", path.string(), e.what());
  }
}

}  // namespace

bool method_learns_reward(const std::string& method) {
  return method == kTrilDsfnMethod || method == kLstdMuMethod || method == kScirlMethod;
}

RunReward load_run_reward(const fs::path& run_dir, const std::string& env_id) {
  const std::string run = run_dir.string();
  require(fs::is_directory(run_dir), "run {}: no such directory", run);
  const fs::path config_path = run_dir / "config.toml";
  require(fs::exists(config_path), "run {}: no config.toml (not a batchirl irl run)", run);
  // A `batchirl gmmil` run has its own config.toml, which IrlConfig would reject key by key; its
  // MMD reward is recomputed from the policy's own samples every iteration, so there is no fixed
  // r(s,a) to hand on: say that instead.
  if (const fs::path result_path = run_dir / "result.json"; fs::exists(result_path)) {
    json result;
    try {
      result = json::parse(read_text_file(result_path));
    } catch (const json::exception&) {
      // load_irl_config and read_json below name what is wrong.
    }
    require(!(result.is_object() && result.value("method", json()) == "gmmil"),
            "run {}: method gmmil learns no fixed reward (its MMD reward is recomputed from the "
            "policy's own samples every iteration)",
            run);
  }
  const IrlConfig config = load_irl_config(config_path);
  RunReward out;
  out.method = config.method;
  out.seed = config.seed;
  require(method_learns_reward(config.method), "run {}: method {} learns no reward", run,
          config.method);
  const json result = read_json(run_dir / "result.json", run);
  require(result.is_object(), "{}: not a JSON object", (run_dir / "result.json").string());
  out.env_id = reading_json((run_dir / "result.json").string() + ": env_id",
                            [&] { return result.value("env_id", std::string()); });
  out.data = result.contains("data") && result["data"].is_string()
                 ? result["data"].get<std::string>()
                 : std::string();
  reading_json((run_dir / "result.json").string(), [&] {
    out.data_episodes = result.value("data_episodes", 0);
    for (const char* key : {"train_episodes", "validation_episodes"})
      if (result.contains(key))
        for (int e : result[key].get<std::vector<int>>()) out.seen_episodes.push_back(e);
  });
  std::sort(out.seen_episodes.begin(), out.seen_episodes.end());
  require(out.data_episodes >= 0, "{}: data_episodes: must be >= 0, got {}",
          (run_dir / "result.json").string(), out.data_episodes);
  require(env_id.empty() || out.env_id.empty() || out.env_id == env_id,
          "run {}: trained on {} data, not {}", run, out.env_id, env_id);
  if (out.env_id.empty()) out.env_id = env_id;

  // φ, as the method built it.
  const std::string where = (run_dir / "config.toml").string();
  if (config.method == kTrilDsfnMethod) {
    out.phi =
        std::make_shared<il::TrilFeatures>(il::load_tril(run_dir / "tril.h5"), config.features);
  } else if (config.baseline.features == "tril") {
    const std::string file = config.baseline.pi0 == "bc" ? "tril_features.h5" : "tril.h5";
    // The baselines' own loader, as their policy files name this φ.
    out.phi = load_baseline_features(
        json{{"type", "tril"}, {"model", file}, {"mode", enum_name(config.features)}}, run_dir,
        where);
  } else {
    require(!out.env_id.empty(), "run {}: result.json names no env_id for the basis", run);
    out.phi =
        std::make_shared<irl::BasisFeatureMap>(irl::basis_recipe_for_env(out.env_id, config.seed));
  }

  // w, which must be for this φ.
  const fs::path weights_path = run_dir / "reward_weights.json";
  const json rw = read_json(weights_path, run);
  const std::string wwhere = weights_path.string();
  require(rw.contains("w") && rw["w"].is_array(), "{}: w: missing", wwhere);
  std::vector<double> w;
  try {
    w = rw["w"].get<std::vector<double>>();
  } catch (const json::exception&) {
    fail("{}: w: not a list of numbers", wwhere);
  }
  const std::string features =
      reading_json(wwhere + ": features", [&] { return rw.value("features", out.phi->name()); });
  require(features == out.phi->name(), "{}: features '{}' but the run's φ is '{}'", wwhere,
          features, out.phi->name());
  require(static_cast<int>(w.size()) == out.phi->dim(), "{}: w has {} values but φ ({}) has {}",
          wwhere, w.size(), out.phi->name(), out.phi->dim());
  out.w = Eigen::Map<const Eigen::VectorXd>(w.data(), static_cast<Eigen::Index>(w.size()));
  return out;
}

}  // namespace batchirl
