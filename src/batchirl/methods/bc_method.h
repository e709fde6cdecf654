// bc — behaviour cloning: the TRIL network without its transition head (λ = 0), the thesis's
// "IL (not regularised)". Settings: [tril] (λ is recorded as 0).
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kBcMethod[] = "bc";
MethodResult run_bc(const MethodContext& ctx);

}  // namespace batchirl
