#include "batchirl/methods/tril_method.h"

#include "batchirl/methods/stages.h"

namespace batchirl {

MethodResult run_tril(const MethodContext& ctx) {
  Pi0 pi0 = pi0_stage(ctx, /*bc=*/false);
  MethodResult r;
  r.final_policy = pi0.policy;
  r.final_policy_record = {{"kind", "file"}, {"path", pi0.file}};
  return r;
}

namespace {
const bool registered = register_method({
    .name = kTrilMethod,
    .summary = "TRIL's π0: action head of the network trained on CE + λ·next-state loss",
    .run = run_tril,
});
}  // namespace

}  // namespace batchirl
