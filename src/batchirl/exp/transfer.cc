#include "batchirl/exp/transfer.h"

#include <chrono>

#include "batchirl/core/error.h"
#include "batchirl/env/env.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/run_reward.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

json run_transfer(const TransferRunOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  require(o.reward == "learned" || o.reward == "random" || o.reward == "zero",
          "transfer: --reward: unknown '{}' (expected learned, random or zero)", o.reward);
  auto env = make_env(o.env_id);
  const EnvSpec& spec = env->spec();
  // Every kind reads the run: `random` keeps its φ, and `zero` is a control of the same run.
  const RunReward rr = load_run_reward(o.run_dir, spec.id);
  std::shared_ptr<const FeatureMap> phi = rr.phi;
  Eigen::VectorXd w = rr.w;
  if (o.reward == "random") {
    w = random_unit_weights(phi->dim(), o.seed + 424242ULL);
  } else if (o.reward == "zero") {
    phi = std::make_shared<ConstantFeatures>(spec.obs_dim, spec.num_actions);
    w = Eigen::VectorXd::Zero(1);
  }

  const std::string expert_path =
      o.expert.empty() ? (fs::path("models/experts") / spec.id / "model.h5").string() : o.expert;
  std::shared_ptr<const Policy> expert;
  if (fs::exists(expert_path)) {
    expert = load_policy_file(expert_path);
  } else {
    require(o.expert.empty(), "transfer: --expert {}: no such file", o.expert);
  }

  TransferSettings s;
  s.dqn = o.dqn;
  s.dqn.seed = o.seed;
  s.eval.episodes = o.episodes;
  s.eval.seed = o.seed;
  const TransferResult r = transfer(*env, phi, w, expert.get(), s);
  json j = to_json(r);
  j["env"] = spec.id;
  j["run"] = o.run_dir.string();
  j["method"] = rr.method;
  j["reward"] = o.reward;
  j["features"] = phi->name();
  j["seed"] = o.seed;
  j["episodes"] = o.episodes;
  j["steps"] = r.steps;
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return j;
}

}  // namespace batchirl
