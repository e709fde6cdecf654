// lstd-mu — the thesis's LSTD-μ baseline (Klein et al. 2011; §3.4.1): batch apprenticeship
// learning with LSTD-μ in place of DSFN, the same loop and offline solver, on the hand-made basis
// (or TRIL's φ) with a BC π0. Settings: [baseline] (features, pi0, lstd), [dqn], [al].
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kLstdMuMethod[] = "lstd-mu";
MethodResult run_lstd_mu(const MethodContext& ctx);

}  // namespace batchirl
