// random — the uniform policy π(a|s) = 1/|A|: nothing is trained (the thesis's lower reference).
// No settings. Rollouts sample it (its argmax would always be action 0).
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kRandomMethod[] = "random";
MethodResult run_random(const MethodContext& ctx);

}  // namespace batchirl
