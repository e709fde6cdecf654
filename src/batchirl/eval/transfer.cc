#include "batchirl/eval/transfer.h"

#include <chrono>
#include <cmath>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl {
using nlohmann::json;

RewardEnv::RewardEnv(Env& env, std::shared_ptr<const FeatureMap> phi, Eigen::VectorXd w)
    : env_(env), phi_(std::move(phi)), w_(std::move(w)) {
  require(phi_ != nullptr, "transfer: no feature map");
  const EnvSpec& s = env_.spec();
  require(phi_->obs_dim() == s.obs_dim && phi_->num_actions() == s.num_actions,
          "transfer: features {} ({} obs, {} actions) do not fit {} ({} obs, {} actions)",
          phi_->name(), phi_->obs_dim(), phi_->num_actions(), s.id, s.obs_dim, s.num_actions);
  require(w_.size() == phi_->dim(), "transfer: w has {} values but features {} have {} dims",
          w_.size(), phi_->name(), phi_->dim());
  obs_.resize(1, s.obs_dim);
}

double RewardEnv::reward(std::span<const float> obs, int action) const {
  for (int i = 0; i < obs_.cols(); ++i) obs_(0, i) = obs[static_cast<std::size_t>(i)];
  const int32_t a = action;
  phi_->features(obs_, std::span<const int32_t>(&a, 1), out_);
  double r = 0.0;
  for (int j = 0; j < phi_->dim(); ++j) r += out_(0, j) * w_[j];
  return r;
}

StepResult RewardEnv::step(ActionView view) {
  // φ of the observation before the step; a bad action is the wrapped env's error, not φ's.
  // φ takes discrete actions (FeatureMap), so a Box action is refused here.
  require(view.is_discrete(), "{}: reward transfer needs discrete actions", env_.spec().id);
  const int action = view.index();
  require(action >= 0 && action < env_.spec().num_actions, "{}: action {} not in [0, {})",
          env_.spec().id, action, env_.spec().num_actions);
  const double r = reward(env_.observation(), action);
  StepResult out = env_.step(action);
  out.reward = r;  // the env's own reward never reaches the learner
  return out;
}

void ConstantFeatures::features(const RowMatrixF& obs, std::span<const int32_t>,
                                RowMatrixD& out) const {
  out.setOnes(obs.rows(), 1);
}

Eigen::VectorXd random_unit_weights(int dim, uint64_t seed) {
  require(dim > 0, "transfer: random weights need dim > 0");
  Pcg64 rng{SeedSequence(seed)};
  Eigen::VectorXd w(dim);
  for (int i = 0; i < dim; ++i) w[i] = rng.normal();
  return w / w.norm();
}

TransferResult transfer(Env& env, std::shared_ptr<const FeatureMap> phi, const Eigen::VectorXd& w,
                        const Policy* expert, const TransferSettings& settings) {
  RewardEnv wrapped(env, std::move(phi), w);
  rl::OnlineDqnSettings s = settings.dqn;
  // Steps only: the online DQN's stopping rule compares its greedy evaluations with the env's
  // reward threshold, but those evaluations run on the wrapped env, i.e. in the learned reward,
  // whose scale has nothing to do with the threshold (a reward in [0, 1]^d · w can never reach
  // 195, a constant one could "solve" by surviving). Judging on the true env instead would let
  // the true reward pick the weights. So the rule is off (+inf) and the run lasts max_steps; the
  // evaluations stay, in the learned reward only, and choose the returned weights (best_policy:
  // the learner's own objective, no true reward involved).
  s.target_return = std::numeric_limits<double>::infinity();
  s.checkpoint_every = 0;
  s.checkpoint_path.clear();
  const auto start = std::chrono::steady_clock::now();
  rl::OnlineDqn dqn(wrapped, s);
  TransferResult out;
  out.solved = dqn.run();
  out.train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.steps = dqn.steps();
  out.episodes = dqn.episodes();
  out.gradient_steps = dqn.gradient_steps();
  out.learned_evaluations = dqn.evaluations();
  out.policy = dqn.best_policy();
  out.eval = evaluate(env, *out.policy, expert, nullptr, settings.eval);
  return out;
}

json to_json(const TransferResult& r) {
  json j = to_json(r.eval);
  json evals = json::array();
  for (const rl::EvalPoint& e : r.learned_evaluations)
    evals.push_back({{"step", e.step}, {"episodes", e.episodes}, {"mean", e.mean}});
  j["dqn"] = {{"steps", r.steps},
              {"episodes", r.episodes},
              {"gradient_steps", r.gradient_steps},
              {"stopping_rule_fired", r.solved},
              {"stop", r.solved ? "target_return" : "max_steps"},
              {"seconds", r.train_seconds},
              {"learned_reward_evaluations", evals}};
  return j;
}

}  // namespace batchirl
