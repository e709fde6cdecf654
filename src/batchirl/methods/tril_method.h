// tril — transition-regularised imitation learning alone (thesis §4.4): π0 of the TRIL network,
// no IRL loop. Settings: [tril].
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kTrilMethod[] = "tril";
MethodResult run_tril(const MethodContext& ctx);

}  // namespace batchirl
