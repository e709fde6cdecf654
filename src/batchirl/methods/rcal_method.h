// rcal — RCAL (Piot, Geist & Pietquin 2014, AAMAS; thesis §3.4.3; il/rcal.h): a Q-network score
// function trained on the train split's expert transitions by the large-margin classification
// loss plus λ times the L1 norm of the reward it implies, R = Q(s,a) − γ·max_b Q(s′,b), for a fixed
// number of steps; the answer is its greedy policy (policies/rcal.h5, a Q-network model file), R is
// the recovered reward. The validation split is only evaluated (loss, top-1), never used to stop
// or select. Settings: [rcal] (il::RcalSettings). No published strict-batch curve exists for it.
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kRcalMethod[] = "rcal";
inline constexpr char kRcalFile[] = "policies/rcal.h5";
MethodResult run_rcal(const MethodContext& ctx);

}  // namespace batchirl
