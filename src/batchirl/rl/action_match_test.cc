#include "batchirl/rl/action_match.h"

#include <gtest/gtest.h>

#include "batchirl/core/error.h"
#include "batchirl/eval/collect.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl {
namespace {

using LeanPolicy = test_util::LeanCartPolePolicy;

TEST(ActionMatchTest, TopKCountsRanksWithLowIndexTieBreak) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 2;
  Dataset lean = collect_episodes(*env, LeanPolicy(), s);
  EXPECT_DOUBLE_EQ(top_k_match(LeanPolicy(), lean, 1), 1.0);
  EXPECT_DOUBLE_EQ(top_k_match(LeanPolicy(), lean, 2), 1.0);
  // Uniform scores: top-1 is action 0 by the tie rule.
  int64_t zeros = 0;
  for (int a : lean.actions) zeros += a == 0;
  EXPECT_DOUBLE_EQ(top_k_match(RandomPolicy(4, 2), lean, 1),
                   static_cast<double>(zeros) / lean.num_transitions());
  EXPECT_THROW(top_k_match(LeanPolicy(), lean, 0), Error);
}

}  // namespace
}  // namespace batchirl
