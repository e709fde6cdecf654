// The baselines' hand-made bases (irl/basis_features.h) behind the FeatureMap interface, chosen by
// environment as thesis §4.5.1 does (MountainCar: 25 Gaussian kernels; CartPole, Acrobot: 100
// random Fourier features), fitted on states drawn uniformly from the env's observation box.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/irl/basis_features.h"
#include "batchirl/rl/feature_map.h"

namespace batchirl::irl {

// What fits a basis: the kind, the observation box, |A| and the seed. Enough to refit it exactly.
struct BasisRecipe {
  std::string env_id;  // for messages and records
  std::string kind;    // "gaussian" or "fourier"
  std::vector<float> obs_low, obs_high;
  int num_actions = 0;
  GaussianKernelSettings gaussian;  // used when kind == "gaussian"
  RandomFourierSettings fourier;    // used when kind == "fourier"
};

// The thesis's recipe for a Gymnasium id (the box comes from env_spec, no environment is made):
// MountainCar-v0 → gaussian; CartPole-v0/v1, Acrobot-v1 → fourier. Error for any other id
// (including "") naming it. seed goes into both settings.
BasisRecipe basis_recipe_for_env(const std::string& env_id, uint64_t seed);

class BasisFeatureMap : public FeatureMap {
 public:
  explicit BasisFeatureMap(const BasisRecipe& recipe);  // fits; Error on a bad recipe
  int dim() const override { return basis_.dim(); }
  int num_actions() const override { return basis_.num_actions(); }
  int obs_dim() const override { return basis_.obs_dim(); }
  // Row i = onehot(actions[i]) ⊗ ψ(obs_i). Error on a width mismatch or an action out of range.
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override;
  std::string name() const override { return "basis:" + recipe_.kind; }
  const BasisFeatures& basis() const { return basis_; }
  const BasisRecipe& recipe() const { return recipe_; }

  // The recipe plus the fitted parameters (mean, scale, centres and σ, or weights and offsets).
  nlohmann::json to_json() const;
  // Refits from the recipe in j and checks the result against the stored parameters (|Δ| ≤ 1e-9),
  // so a file never silently means a different basis. Error naming `where` and the field.
  static BasisFeatureMap from_json(const nlohmann::json& j, const std::string& where);

 private:
  BasisRecipe recipe_;
  BasisFeatures basis_;
};

}  // namespace batchirl::irl
