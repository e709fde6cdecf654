// edm — EDM, energy-based distribution matching (Jarrett, Bica & van der Schaar 2020, NeurIPS;
// il/edm.h): one network is the policy (softmax of its logits) and an energy-based model of the
// expert's state occupancy (their log-sum-exp), trained by cross-entropy plus a contrastive term
// against persistent SGLD samples, for a fixed number of steps. The answer is its greedy policy
// (policies/edm.h5); it learns no reward. The validation split is only evaluated (cross-entropy,
// top-1). Settings: [edm] (il::EdmSettings). Published (IQ-Learn Fig. 2, N = 1/3/7/10/15):
// CartPole 220/450/495/500/500, Acrobot −125/−75/…, LunarLander 0/195/240/245/250.
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kEdmMethod[] = "edm";
inline constexpr char kEdmFile[] = "policies/edm.h5";
MethodResult run_edm(const MethodContext& ctx);

}  // namespace batchirl
