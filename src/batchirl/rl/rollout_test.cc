#include "batchirl/rl/rollout.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl {
namespace {

using LeanPolicy = test_util::LeanCartPolePolicy;

TEST(RolloutTest, LeanControllerBalancesAndRandomDoesNot) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 20;
  ReturnStats lean = rollout_returns(*env, LeanPolicy(), s);
  EXPECT_DOUBLE_EQ(lean.mean, 200.0);
  EXPECT_DOUBLE_EQ(lean.std, 0.0);
  s.stochastic = true;
  ReturnStats random = rollout_returns(*env, RandomPolicy(4, 2), s);
  EXPECT_LT(random.mean, 40.0);
  EXPECT_GT(random.mean, 10.0);
}

TEST(RolloutTest, SameSeedSameReturnsAndSeedsLineUpWithReset) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 5;
  s.seed = 42;
  s.stochastic = true;
  RandomPolicy pi(4, 2);
  EXPECT_EQ(rollout_returns(*env, pi, s).returns, rollout_returns(*env, pi, s).returns);
  // Episode k starts from reset(seed + k).
  test_util::RecordingPolicy recorder(pi);
  const ReturnStats r = rollout_returns(*env, recorder, s);
  const auto starts = recorder.starts(r.lengths);
  ASSERT_EQ(starts.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    env->reset(42 + k);
    auto o = env->observation();
    for (int i = 0; i < 4; ++i) EXPECT_EQ(starts[k][i], o[i]) << k;
  }
}

TEST(RolloutTest, MixtureFollowsOneComponentPerEpisode) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 40;
  auto lean = std::make_shared<LeanPolicy>();
  auto random = std::make_shared<RandomPolicy>(4, 2);
  MixturePolicy mix({lean, random}, {0.5, 0.5});
  ReturnStats r = rollout_returns(*env, mix, s);
  int full = 0;
  for (double x : r.returns) full += x == 200.0;
  // Roughly half the episodes use the balancing controller; random never reaches 200.
  EXPECT_GT(full, 10);
  EXPECT_LT(full, 30);
}

TEST(RolloutTest, RejectsPolicyThatDoesNotFit) {
  auto env = make_env("MountainCar-v0");
  EXPECT_THROW(rollout_returns(*env, LeanPolicy(), RolloutSettings{}), Error);
  RolloutSettings s;
  s.episodes = 0;
  EXPECT_THROW(rollout_returns(*env, RandomPolicy(2, 3), s), Error);
}

TEST(RolloutTest, NormalizedReturn) {
  EXPECT_DOUBLE_EQ(normalized_return(110, 20, 200), 0.5);
  EXPECT_THROW(normalized_return(1, 5, 5), Error);
}

}  // namespace
}  // namespace batchirl
