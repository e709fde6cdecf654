// tril+dsfn — the thesis's batch IRL (Algorithm 3 with DSFN, §4.3–4.5): TRIL gives π0 and the
// reward features φ; DSFN estimates μ^π of each candidate from the batch; max-margin gives w; the
// offline Double DQN solves r = wᵀφ on the batch. Settings: [tril], [dsfn], [dqn], [al] and the
// run's features / expert_mu.
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kTrilDsfnMethod[] = "tril+dsfn";
MethodResult run_tril_dsfn(const MethodContext& ctx);

}  // namespace batchirl
