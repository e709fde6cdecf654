#include "batchirl/methods/tril_method.h"

#include "batchirl/methods/stages.h"

namespace batchirl {

MethodResult run_tril(const MethodContext& ctx) {
  const Pi0 pi0 = pi0_stage(ctx, /*bc=*/false);
  MethodResult r = pi0_result(pi0);
  const il::TrilHistory& h = pi0.model.history;
  r.extra["tril"] =
      training_record(h.iterations_run, h.best_iteration, h.best_val_loss, "val_loss");
  return r;
}

namespace {
const bool tril_registered = register_method({
    .name = kTrilMethod,
    .summary = "TRIL's π0: action head of the network trained on CE + λ·next-state loss",
    .run = run_tril,
});
}  // namespace

}  // namespace batchirl
