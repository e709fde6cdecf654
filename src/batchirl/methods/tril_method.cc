#include "batchirl/methods/tril_method.h"

#include "batchirl/methods/stages.h"

namespace batchirl {

MethodResult run_tril(const MethodContext& ctx) {
  const Pi0 pi0 = pi0_stage(ctx, /*bc=*/false);
  return pi0_result(ctx, pi0, "tril");
}

namespace {
const bool tril_registered = register_method({
    .name = kTrilMethod,
    .summary = "TRIL's π0: action head of the network trained on CE + λ·next-state loss",
    .online_selection = true,  // with tril.stopping = "fixed" (il/tril.h)
    .configure = check_pi0_online_selection,
    .run = run_tril,
});
}  // namespace

}  // namespace batchirl
