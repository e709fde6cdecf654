#include "batchirl/eval/collect.h"

#include <gtest/gtest.h>

#include "batchirl/core/error.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl {
namespace {

using LeanPolicy = test_util::LeanCartPolePolicy;

TEST(CollectTest, EpisodesStartFromResetSeeds) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 5;
  s.seed = 42;
  s.stochastic = true;
  RandomPolicy pi(4, 2);
  // Episode k starts from reset(seed + k), as rollout_returns' episodes do.
  Dataset d = collect_episodes(*env, pi, s);
  ASSERT_EQ(d.num_episodes(), 5);
  EXPECT_EQ(d.episode_returns(), rollout_returns(*env, pi, s).returns);
  env->reset(44);
  auto o = env->observation();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(d.observations(d.episode_begin(2), i), o[i]);
}

TEST(CollectTest, KeepsGymnasiumFlagsAndChainsObservations) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 3;
  Dataset lean = collect_episodes(*env, LeanPolicy(), s);
  ASSERT_EQ(lean.num_episodes(), 3);
  for (int e = 0; e < 3; ++e) {
    EXPECT_EQ(lean.episode_length(e), 200);
    EXPECT_EQ(lean.truncated[lean.episode_end(e) - 1], 1);
    EXPECT_EQ(lean.terminated[lean.episode_end(e) - 1], 0);
    for (int64_t i = lean.episode_begin(e); i + 1 < lean.episode_end(e); ++i) {
      ASSERT_EQ(lean.next_observations.row(i), lean.observations.row(i + 1));
    }
  }
  s.stochastic = true;
  Dataset random = collect_episodes(*env, RandomPolicy(4, 2), s);
  for (int e = 0; e < 3; ++e) EXPECT_EQ(random.terminated[random.episode_end(e) - 1], 1);
}

TEST(CollectTest, RejectsPolicyThatDoesNotFit) {
  auto env = make_env("MountainCar-v0");
  EXPECT_THROW(collect_episodes(*env, LeanPolicy(), RolloutSettings{}), Error);
  RolloutSettings s;
  s.episodes = 0;
  EXPECT_THROW(collect_episodes(*env, RandomPolicy(2, 3), s), Error);
}

}  // namespace
}  // namespace batchirl
