#include "batchirl/exp/transfer.h"

#include <chrono>

#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/env/env.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/run_reward.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// 1 / mean |wᵀφ(s,a)| over the (s, a) pairs of the batch the run's method saw (1 if that mean is
// 0): the file's first data_episodes episodes, less the test episodes. Not the whole file: a grid
// cell learns from the first n of a longer recording, and its transfer must not depend on it.
double batch_reward_scale(const RunReward& rr, const fs::path& run_dir, const FeatureMap& phi,
                          const Eigen::VectorXd& w) {
  const std::string result_path = (run_dir / "result.json").string();
  require(!rr.data.empty(), "{}: data: missing (the reward's scale is measured on the run's batch)",
          result_path);
  require(fs::exists(rr.data),
          "{}: data: {} is gone; the reward's scale is measured on the run's batch (pass it back, "
          "or train on the raw scale: transfer --raw-scale)",
          result_path, rr.data);
  Dataset data = load_dataset(rr.data);
  if (rr.data_episodes > 0) {
    require(data.num_episodes() >= rr.data_episodes,
            "{}: data: {} has {} episodes, the run was given {}", result_path, rr.data,
            data.num_episodes(), rr.data_episodes);
    data = data.first_n_episodes(rr.data_episodes);
    if (!rr.seen_episodes.empty()) {
      require(rr.seen_episodes.front() >= 0 && rr.seen_episodes.back() < rr.data_episodes,
              "{}: train/validation episode {} is not among the run's {}", result_path,
              rr.seen_episodes.back(), rr.data_episodes);
      data = data.subset(rr.seen_episodes);
    }
  }
  RowMatrixD f;
  phi.features(data.observations, data.actions, f);
  const double mean_abs = (f * w).cwiseAbs().mean();
  return mean_abs > 0 ? 1.0 / mean_abs : 1.0;
}

}  // namespace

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

  double scale = 1.0;
  if (o.normalize_scale && o.reward != "zero") scale = batch_reward_scale(rr, o.run_dir, *phi, w);
  w *= scale;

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
  j["reward_scale"] = scale;
  j["features"] = phi->name();
  j["seed"] = o.seed;
  j["episodes"] = o.episodes;
  j["steps"] = r.steps;
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return j;
}

}  // namespace batchirl
