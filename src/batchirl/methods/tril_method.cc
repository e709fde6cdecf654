#include "batchirl/methods/tril_method.h"

#include "batchirl/methods/stages.h"

namespace batchirl {

MethodResult run_tril(const MethodContext& ctx) { return pi0_result(pi0_stage(ctx, /*bc=*/false)); }

namespace {
const bool tril_registered = register_method({
    .name = kTrilMethod,
    .summary = "TRIL's π0: action head of the network trained on CE + λ·next-state loss",
    .run = run_tril,
});
}  // namespace

}  // namespace batchirl
