#include "batchirl/methods/random_method.h"

#include "batchirl/core/error.h"

namespace batchirl {

MethodResult run_random(const MethodContext& ctx) {
  MethodResult r;
  r.final_policy = std::make_shared<RandomPolicy>(ctx.data.obs_dim(), ctx.data.num_actions);
  // Nothing to save: result.json's record is the whole policy.
  r.final_policy_record = {
      {"kind", "random"}, {"obs_dim", ctx.data.obs_dim()}, {"num_actions", ctx.data.num_actions}};
  return r;
}

namespace {

std::shared_ptr<const Policy> load_random_record(const nlohmann::json& record,
                                                 const std::filesystem::path&,
                                                 const std::string& where) {
  require(record.contains("obs_dim") && record.contains("num_actions") &&
              record["obs_dim"].is_number_integer() && record["num_actions"].is_number_integer(),
          "{}: final_policy: obs_dim / num_actions missing", where);
  const int obs_dim = record["obs_dim"].get<int>(), num_actions = record["num_actions"].get<int>();
  require(obs_dim > 0 && num_actions > 0, "{}: final_policy: obs_dim / num_actions must be > 0",
          where);
  return std::make_shared<RandomPolicy>(obs_dim, num_actions);
}

const bool random_registered = register_method({
    .name = kRandomMethod,
    .summary = "uniform random policy, nothing trained",
    .needs_next_observations = false,
    .run = run_random,
    .policy_records = {{"random", load_random_record}},
});

}  // namespace

}  // namespace batchirl
