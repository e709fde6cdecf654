// What the thesis's baselines (lstd-mu, scirl; §3.4.1–3.4.2, §4.5.1) share: their π0 (BC unless
// [baseline] pi0 = "tril") and their feature map — the hand-made basis for the dataset's env_id,
// or TRIL's φ — with the JSON that names it again in a saved policy file.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/irl/lstd_mu.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/stages.h"
#include "batchirl/rl/feature_map.h"

namespace batchirl {

struct BaselineFeatures {
  std::shared_ptr<const FeatureMap> phi;
  nlohmann::json file_json;  // {"type": "basis", ...} or {"type": "tril", "model": ..., "mode"}
};

// π0 of a baseline: BC, or TRIL when baseline.pi0 = "tril".
Pi0 baseline_pi0_stage(const MethodContext& ctx);
// The baseline's φ: the basis, or TRIL's φ (π0's own model, or a TRIL model trained beside a BC
// π0 as tril_features.h5).
BaselineFeatures baseline_features_stage(const MethodContext& ctx, const Pi0& pi0);
// Fails before any training when the basis does not know the dataset's env id.
void check_baseline(const IrlConfig& config, const Dataset& data, const std::string& data_path);
// A feature map back from its file_json (paths relative to the directory of the file holding it).
std::shared_ptr<const FeatureMap> load_baseline_features(const nlohmann::json& j,
                                                         const std::filesystem::path& dir,
                                                         const std::string& where);
nlohmann::json lstd_info_json(const irl::LstdMuFitInfo& info);

}  // namespace batchirl
