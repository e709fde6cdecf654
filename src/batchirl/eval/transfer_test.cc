#include "batchirl/eval/transfer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/rl/dqn_test_util.h"
#include "batchirl/rl/online_dqn.h"

namespace batchirl {
namespace {

// φ(s,a) = [s_0, ..., s_{d-1}, a]: a reward that depends on the state and the action.
class StateActionFeatures : public FeatureMap {
 public:
  StateActionFeatures(int obs_dim, int num_actions) : obs_dim_(obs_dim), num_actions_(num_actions) {}
  int dim() const override { return obs_dim_ + 1; }
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override {
    out.resize(obs.rows(), dim());
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      for (int j = 0; j < obs_dim_; ++j) out(i, j) = obs(i, j);
      out(i, obs_dim_) = actions[static_cast<std::size_t>(i)];
    }
  }
  std::string name() const override { return "state_action"; }

 private:
  int obs_dim_, num_actions_;
};

// Small and fast, but the online DQN's full code path (evaluations included).
rl::OnlineDqnSettings small_dqn() {
  rl::OnlineDqnSettings s;
  s.hidden = {32, 32};
  s.lr = 1e-3;
  s.max_steps = 2500;
  s.learning_starts = 300;
  s.eps_fraction = 0.3;
  s.eval_every = 500;
  s.eval_episodes = 3;
  s.seed = 5;
  s.quiet = true;
  return s;
}

TransferSettings small_transfer() {
  TransferSettings t;
  t.dqn = small_dqn();
  t.eval.episodes = 5;
  t.eval.seed = 11;
  return t;
}

std::shared_ptr<const FeatureMap> constant(const Env& env) {
  return std::make_shared<ConstantFeatures>(env.spec().obs_dim, env.spec().num_actions);
}

TEST(RewardEnv, ForwardsEverythingButTheReward) {
  auto real = make_env("CartPole-v0");
  auto twin = make_env("CartPole-v0");
  Eigen::VectorXd w(5);
  w << 0.5, -1.0, 2.0, 0.25, 3.0;
  RewardEnv env(*real, std::make_shared<StateActionFeatures>(4, 2), w);
  EXPECT_EQ(env.spec().id, "CartPole-v0");
  env.reset(9);
  twin->reset(9);
  for (int t = 0; t < 300; ++t) {
    const int a = (t * 7 / 3) % 2;
    const std::vector<float> before(env.observation().begin(), env.observation().end());
    double expected = 0.0;
    for (int j = 0; j < 4; ++j) expected += static_cast<double>(before[j]) * w[j];
    expected += a * w[4];
    const StepResult r = env.step(a);
    const StepResult tr = twin->step(a);
    EXPECT_EQ(r.reward, expected) << t;  // φ of the observation before the step
    EXPECT_EQ(r.terminated, tr.terminated) << t;
    EXPECT_EQ(r.truncated, tr.truncated) << t;
    EXPECT_EQ(env.elapsed_steps(), twin->elapsed_steps());
    for (int j = 0; j < 4; ++j) {
      EXPECT_EQ(env.observation()[j], twin->observation()[j]);
      EXPECT_EQ(env.state()[j], twin->state()[j]);
    }
    if (r.terminated || r.truncated) {
      env.reset();
      twin->reset();
    }
  }
  // set_state reaches the wrapped env.
  const std::vector<double> s = {0.1, 0.0, -0.05, 0.0};
  env.set_state(s, 17);
  EXPECT_EQ(real->state()[0], 0.1);
  EXPECT_EQ(real->elapsed_steps(), 17);
  EXPECT_THROW(env.step(2), Error);
}

TEST(RewardEnv, RejectsFeaturesThatDoNotFit) {
  auto env = make_env("CartPole-v0");
  EXPECT_THROW(RewardEnv(*env, constant(*env), Eigen::VectorXd::Ones(2)), Error);
  EXPECT_THROW(RewardEnv(*env, std::make_shared<ConstantFeatures>(2, 3), Eigen::VectorXd::Ones(1)),
               Error);
}

TEST(Transfer, RandomUnitWeightsAreSeededUnitVectors) {
  const Eigen::VectorXd a = random_unit_weights(66, 3);
  EXPECT_NEAR(a.norm(), 1.0, 1e-12);
  EXPECT_EQ(a, random_unit_weights(66, 3));
  EXPECT_NE(a, random_unit_weights(66, 4));
}

// φ = [1], w = [1] is CartPole's own reward: the transfer must be bit for bit the online DQN on
// the unwrapped env (the wrapper forwards everything else exactly), with the stopping rule off.
TEST(Transfer, CartPolesOwnRewardReproducesOnlineDqnBitForBit) {
  auto env = make_env("CartPole-v0");
  const TransferSettings t = small_transfer();
  const TransferResult r = transfer(*env, constant(*env), Eigen::VectorXd::Ones(1), nullptr, t);
  EXPECT_EQ(r.steps, t.dqn.max_steps);
  EXPECT_FALSE(r.solved);

  rl::OnlineDqnSettings s = t.dqn;
  s.target_return = std::numeric_limits<double>::infinity();
  auto plain_env = make_env("CartPole-v0");
  rl::OnlineDqn plain(*plain_env, s);
  plain.run();
  const auto plain_policy = plain.best_policy();
  const auto* q = dynamic_cast<const rl::QPolicy*>(r.policy.get());
  ASSERT_NE(q, nullptr);
  EXPECT_TRUE(rl::test_util::same_bits(q->network().params(), plain_policy->network().params()));
  ASSERT_EQ(r.learned_evaluations.size(), plain.evaluations().size());
  for (std::size_t i = 0; i < r.learned_evaluations.size(); ++i)
    EXPECT_EQ(r.learned_evaluations[i].mean, plain.evaluations()[i].mean);
  const EvalResult e = evaluate(*plain_env, *plain_policy, nullptr, nullptr, t.eval);
  EXPECT_EQ(r.eval.policy.mean, e.policy.mean);
  EXPECT_EQ(r.eval.policy.std, e.policy.std);
  // The learned reward here is the true one, so the learner's evaluations are true returns.
  for (const rl::EvalPoint& p : r.learned_evaluations) EXPECT_GT(p.mean, 0.0);
}

// The env's reward never reaches the learner: the negated reward and the zero reward train other
// weights from the same seeds, and the learner's evaluations are in the wrapped reward.
TEST(Transfer, TheLearnerSeesOnlyTheWrappedReward) {
  auto env = make_env("CartPole-v0");
  const TransferSettings t = small_transfer();
  const TransferResult plus = transfer(*env, constant(*env), Eigen::VectorXd::Ones(1), nullptr, t);
  const TransferResult minus =
      transfer(*env, constant(*env), -Eigen::VectorXd::Ones(1), nullptr, t);
  const TransferResult zero = transfer(*env, constant(*env), Eigen::VectorXd::Zero(1), nullptr, t);
  auto params = [](const TransferResult& r) {
    return dynamic_cast<const rl::QPolicy&>(*r.policy).network().params();
  };
  EXPECT_FALSE(rl::test_util::same_bits(params(plus), params(minus)));
  EXPECT_FALSE(rl::test_util::same_bits(params(plus), params(zero)));
  for (const rl::EvalPoint& p : minus.learned_evaluations) EXPECT_LT(p.mean, 0.0);
  for (const rl::EvalPoint& p : zero.learned_evaluations) EXPECT_EQ(p.mean, 0.0);
  // Evaluated on the true return, whatever the training reward (+1 per CartPole step).
  for (const TransferResult* r : {&plus, &minus, &zero}) {
    EXPECT_GT(r->eval.policy.mean, 0.0);
    EXPECT_EQ(r->steps, t.dqn.max_steps);
  }
}

// A known reward is recovered: CartPole's own reward through φ = [1], w = [1] teaches balancing
// (as OnlineDqn.LearnsCartPole does on the true reward); the zero reward does not.
TEST(Transfer, KnownRewardTeachesTheTaskAndZeroDoesNot) {
  auto env = make_env("CartPole-v0");
  TransferSettings t = small_transfer();
  t.dqn.hidden = {64, 64};
  t.dqn.max_steps = 12000;
  t.dqn.learning_starts = 500;
  t.dqn.eval_every = 2000;
  t.dqn.seed = 3;
  t.eval.episodes = 20;
  const TransferResult known =
      transfer(*env, constant(*env), Eigen::VectorXd::Ones(1), nullptr, t);
  const TransferResult zero = transfer(*env, constant(*env), Eigen::VectorXd::Zero(1), nullptr, t);
  EXPECT_GT(known.eval.policy.mean, 100.0) << "random play averages about 22";
  EXPECT_LT(zero.eval.policy.mean, known.eval.policy.mean);
}

TEST(Transfer, ToJsonHasTheEvaluationAndTheDqnSummary) {
  auto env = make_env("CartPole-v0");
  TransferSettings t = small_transfer();
  t.dqn.max_steps = 600;
  const nlohmann::json j =
      to_json(transfer(*env, constant(*env), Eigen::VectorXd::Ones(1), nullptr, t));
  for (const char* k : {"mean_return", "std_return", "normalized_return", "random_return"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["dqn"]["steps"], 600);
  EXPECT_EQ(j["dqn"]["stopping_rule_fired"], false);
  EXPECT_EQ(j["dqn"]["stop"], "max_steps");
}

}  // namespace
}  // namespace batchirl
