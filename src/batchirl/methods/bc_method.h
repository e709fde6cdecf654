// bc — behaviour cloning, the thesis's supervised baseline: a map S → A learned from the
// demonstrations alone. Discrete actions: the TRIL network without its transition head (λ = 0),
// the thesis's "IL (not regularised)", trained with the cross-entropy; writes tril.h5. Box actions
// (thesis §5.4: "the mean squared error loss for continuous actions"): the same trunk with a
// linear head regressing the action, il/continuous_bc.h; writes bc.h5, a Gaussian policy whose
// greedy action is μ(s). Settings: [tril] (λ is recorded as 0) on both.
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kBcMethod[] = "bc";
MethodResult run_bc(const MethodContext& ctx);

}  // namespace batchirl
