#include "batchirl/methods/baseline_features.h"

#include "batchirl/core/error.h"
#include "batchirl/il/tril.h"
#include "batchirl/irl/basis_feature_map.h"

namespace batchirl {
using nlohmann::json;

Pi0 baseline_pi0_stage(const MethodContext& ctx) {
  return pi0_stage(ctx, /*bc=*/ctx.config.baseline.pi0 == "bc");
}

BaselineFeatures baseline_features_stage(const MethodContext& ctx, const Pi0& pi0) {
  const IrlConfig& config = ctx.config;
  BaselineFeatures out;
  if (config.baseline.features == "tril") {
    std::string file = pi0.file;
    std::shared_ptr<const il::TrilFeatures> phi;
    if (config.baseline.pi0 == "bc") {
      file = "tril_features.h5";
      phi = std::make_shared<il::TrilFeatures>(tril_features_stage(ctx, file), config.features);
    } else {
      phi = std::make_shared<il::TrilFeatures>(pi0.model, config.features);
    }
    out = {phi, json{{"type", "tril"}, {"model", "../" + file}, {"mode", config.features}}};
  } else {
    // The basis is fitted on the env's observation box: the env id must be known.
    auto basis = std::make_shared<irl::BasisFeatureMap>(
        irl::basis_recipe_for_env(ctx.data.env_id, config.seed));
    require(basis->obs_dim() == ctx.data.obs_dim() && basis->num_actions() == ctx.data.num_actions,
            "irl: the {} basis ({} obs, {} actions) does not fit the dataset ({} obs, {} actions)",
            ctx.data.env_id, basis->obs_dim(), basis->num_actions(), ctx.data.obs_dim(),
            ctx.data.num_actions);
    out = {basis, json{{"type", "basis"}, {"basis", basis->to_json()}}};
  }
  ctx.log("features: {} ({} dims)", out.phi->name(), out.phi->dim());
  return out;
}

void check_baseline(const IrlConfig& config, const Dataset& data, const std::string&) {
  if (config.baseline.features == "basis") irl::basis_recipe_for_env(data.env_id, config.seed);
}

std::shared_ptr<const FeatureMap> load_baseline_features(const json& f,
                                                         const std::filesystem::path& dir,
                                                         const std::string& where) {
  require(f.is_object(), "{}: features: missing", where);
  const std::string type = f.value("type", "");
  if (type == "basis") {
    require(f.contains("basis"), "{}: features.basis: missing", where);
    return std::make_shared<irl::BasisFeatureMap>(
        irl::BasisFeatureMap::from_json(f["basis"], where + ": features.basis"));
  }
  if (type == "tril") {
    require(f.contains("model") && f["model"].is_string() && f.contains("mode"),
            "{}: features: model / mode missing", where);
    return std::make_shared<il::TrilFeatures>(
        il::load_tril(dir / f["model"].get<std::string>()),
        parse_enum<il::TrilFeatureMode>(f.value("mode", ""), where + ": features.mode"));
  }
  fail("{}: features.type: unknown '{}' (expected basis or tril)", where, type);
}

json lstd_info_json(const irl::LstdMuFitInfo& i) {
  return {{"transitions", i.transitions}, {"dim_psi", i.dim_psi},         {"rank", i.rank},
          {"fallback", i.fallback},       {"pivot_ratio", i.pivot_ratio}, {"residual", i.residual}};
}

}  // namespace batchirl
