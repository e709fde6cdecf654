// Feature expectations of a policy by rollouts in TRIL's learned transition model: the one μ
// estimate from an expert-only batch that does not depend on Q-like values at actions the expert
// never took. DSFN (and LSTD-μ) bootstrap ψ(s′, a′) over the candidate's actions; where a′ is
// not in the batch, ψ is extrapolation, and for the uniform policy it is measured to collapse
// (its discounted mass Σ(1−γ)γ^t came out 0.02–0.2 on every control task, where the truth is
// 0.2 on CartPole and ≈ 1 on MountainCar and Acrobot, which a uniform policy never solves).
// TRIL's transition head predicts s′ from [φ_TRIL(s) | onehot(a)] for *every* action, so the
// candidate's trajectories can be imagined instead.
//
// The model knows nothing of termination (an expert-only batch shows none where the expert does
// not go), so imagined episodes run to the horizon, optionally halted (absorbing, φ = 0 after)
// where the imagined state leaves the batch's support: its z-scored distance to the nearest
// batch state, per √dim, above halt_distance (MOReL's "unknown state" HALT, Kidambi et al. 2020).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "batchirl/core/types.h"
#include "batchirl/il/tril.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl::il {

struct ModelRolloutSettings {
  double gamma = 0.99;
  int rollouts = 256;         // imagined episodes, starts cycled over the given start states
  double tail = 1e-3;         // horizon: the first t with γ^t < tail (688 steps at γ 0.99)
  double halt_distance = 0;   // 0 = never halt; else the support test above (z-units per √dim)
  int support_points = 4096;  // batch states kept for the support test (evenly strided)
  uint64_t seed = 0;
};

struct ModelRolloutResult {
  Eigen::VectorXd mu;       // mean over rollouts of Σ_t γ^t φ(s_t, a_t) (not scaled by 1 − γ)
  double mean_length = 0;   // imagined steps before the horizon or the halt
  double halted_share = 0;  // rollouts that halted
};

// support: the batch's observations (raw units) for the halt test (unused when halt_distance is
// 0). Error when the model has no transition head, or on a dimension mismatch.
ModelRolloutResult model_feature_expectations(const TrilModel& model, const FeatureMap& phi,
                                              const Policy& policy, const RowMatrixF& starts,
                                              const RowMatrixF& support,
                                              const ModelRolloutSettings& settings);

}  // namespace batchirl::il
