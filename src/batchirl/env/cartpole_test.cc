#include "batchirl/env/cartpole.h"

#include <gtest/gtest.h>

#include <string>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

TEST(CartPoleTest, TimeLimitTruncatesAtMaxEpisodeSteps) {
  for (const auto& [id, limit] : {std::pair{"CartPole-v0", 200}, std::pair{"CartPole-v1", 500}}) {
    CartPole env(env_spec(id));
    const double upright[4] = {0.0, 0.0, 0.0, 0.0};
    env.set_state(upright, limit - 2);
    StepResult r = env.step(1);
    EXPECT_FALSE(r.truncated) << id;
    EXPECT_EQ(env.elapsed_steps(), limit - 1);
    r = env.step(0);
    EXPECT_TRUE(r.truncated) << id;
    EXPECT_FALSE(r.terminated) << id;
    EXPECT_EQ(r.reward, 1.0);
    // Stepping past the limit is allowed and stays truncated.
    r = env.step(1);
    EXPECT_TRUE(r.truncated);
    EXPECT_EQ(env.elapsed_steps(), limit + 1);
    env.reset(3);
    EXPECT_EQ(env.elapsed_steps(), 0);
  }
}

TEST(CartPoleTest, CountsStepsFromReset) {
  CartPole env(env_spec("CartPole-v0"));
  env.reset(11);
  // Keep the pole up by pushing towards the side it is falling to.
  int steps = 0;
  StepResult r;
  while (!r.truncated) {
    const auto s = env.state();
    r = env.step(s[2] + 0.5 * s[3] > 0 ? 1 : 0);
    ++steps;
    ASSERT_FALSE(r.terminated) << "balance heuristic failed at step " << steps;
  }
  EXPECT_EQ(steps, 200);
}

TEST(CartPoleTest, TerminatedAndTruncatedTogether) {
  CartPole env(env_spec("CartPole-v0"));
  // From CartPole_edge.csv: x = 2.4 exactly is not terminal, the next step crosses it.
  const double at_wall[4] = {2.4, 0.6951219512195121, 0.0, -0.2926829268292683};
  env.set_state(at_wall, 199);
  const StepResult r = env.step(1);
  EXPECT_TRUE(r.terminated);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.reward, 1.0);  // the terminating step still pays +1
}

TEST(CartPoleTest, RewardAfterTerminationIsZero) {
  CartPole env(env_spec("CartPole-v1"));
  const double falling[4] = {0.0, 0.0, 0.2, 2.0};
  env.set_state(falling);
  EXPECT_TRUE(env.step(1).terminated);
  const StepResult again = env.step(1);
  EXPECT_TRUE(again.terminated);
  EXPECT_EQ(again.reward, 0.0);  // Gymnasium's "undefined behaviour" branch
  env.reset(0);
  EXPECT_EQ(env.step(1).reward, 1.0);
}

TEST(CartPoleTest, ObservationIsFloat32OfState) {
  CartPole env(env_spec("CartPole-v1"));
  env.reset(5);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(env.observation()[i], static_cast<float>(env.state()[i]));
  env.step(0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(env.observation()[i], static_cast<float>(env.state()[i]));
}

TEST(CartPoleTest, ActionOutOfRangeNamesEnvAndAction) {
  CartPole env(env_spec("CartPole-v1"));
  env.reset(0);
  try {
    env.step(2);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "CartPole-v1: action 2 is out of range [0, 2)");
  }
  EXPECT_THROW(env.step(-1), Error);
  EXPECT_EQ(env.elapsed_steps(), 0);  // a rejected action does not count
  const double too_short[2] = {0, 0};
  EXPECT_THROW(env.set_state(too_short), Error);
}

}  // namespace
}  // namespace batchirl
