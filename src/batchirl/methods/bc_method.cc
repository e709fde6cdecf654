#include "batchirl/methods/bc_method.h"

#include "batchirl/methods/stages.h"

namespace batchirl {

MethodResult run_bc(const MethodContext& ctx) { return pi0_result(pi0_stage(ctx, /*bc=*/true)); }

namespace {
const bool bc_registered = register_method({
    .name = kBcMethod,
    .summary = "behaviour cloning (the TRIL network with λ = 0)",
    // config.toml records the λ that ran.
    .configure = [](IrlConfig& c) { c.tril.lambda = 0.0; },
    .run = run_bc,
});
}  // namespace

}  // namespace batchirl
