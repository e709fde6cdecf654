#include "batchirl/eval/collect.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/data/test_util.h"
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

TEST(CollectTest, MinReturnKeepsTheFirstQualifyingEpisodesOfOneStream) {
  auto env = make_env("CartPole-v0");
  RandomPolicy pi(4, 2);
  RolloutSettings s;
  s.seed = 7;
  s.stochastic = true;
  s.action_seed = 99;
  // The unfiltered run of 60 episodes draws the same actions in the same order.
  s.episodes = 60;
  const Dataset all = collect_episodes(*env, pi, s);
  s.episodes = 4;
  const FilteredEpisodes f = collect_episodes_with_return(*env, pi, s, 30.0, 60);
  ASSERT_EQ(f.data.num_episodes(), 4);
  std::vector<int> want;
  for (int e = 0; e < all.num_episodes() && want.size() < 4; ++e)
    if (all.episode_return(e) >= 30.0) want.push_back(e);
  ASSERT_EQ(want.size(), 4u);
  ASSERT_GT(want.back(), 3);  // some episodes were skipped
  testing::expect_same_dataset(f.data, all.subset(want));
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(f.reset_seeds[k], 7u + static_cast<uint64_t>(want[k]));
    EXPECT_GE(f.data.episode_return(k), 30.0);
  }
  EXPECT_EQ(f.attempts, want.back() + 1);  // stops once enough qualified
  // Impossible: every attempt is run and fewer come back.
  const FilteredEpisodes none = collect_episodes_with_return(*env, pi, s, 201.0, 10);
  EXPECT_EQ(none.data.num_episodes(), 0);
  EXPECT_EQ(none.attempts, 10);
  EXPECT_THROW(collect_episodes_with_return(*env, pi, s, 0.0, 3), Error);  // fewer than asked
  EXPECT_THROW(collect_episodes_with_return(*env, pi, s, std::nan(""), 10), Error);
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
