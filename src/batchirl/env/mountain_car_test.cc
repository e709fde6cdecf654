#include "batchirl/env/mountain_car.h"

#include <gtest/gtest.h>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

TEST(MountainCarTest, DoingNothingIsTruncatedAtStep200) {
  MountainCar env(env_spec("MountainCar-v0"));
  env.reset(42);
  EXPECT_EQ(env.state()[1], 0.0);
  EXPECT_GE(env.state()[0], -0.6);
  EXPECT_LT(env.state()[0], -0.4);
  for (int t = 1; t <= 200; ++t) {
    const StepResult r = env.step(1);
    EXPECT_EQ(r.reward, -1.0);
    EXPECT_FALSE(r.terminated);
    ASSERT_EQ(r.truncated, t == 200) << t;
  }
}

TEST(MountainCarTest, GoalTerminatesWithRewardMinusOne) {
  MountainCar env(env_spec("MountainCar-v0"));
  const double near_goal[2] = {0.49, 0.02};
  env.set_state(near_goal, 199);
  const StepResult r = env.step(2);
  EXPECT_TRUE(r.terminated);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.reward, -1.0);
  // Past the goal but moving left: not terminal.
  const double backwards[2] = {0.55, -0.01};
  env.set_state(backwards);
  EXPECT_FALSE(env.step(0).terminated);
}

TEST(MountainCarTest, LeftWallStopsTheCar) {
  MountainCar env(env_spec("MountainCar-v0"));
  const double at_wall[2] = {-1.19, -0.05};
  env.set_state(at_wall);
  env.step(0);
  EXPECT_EQ(env.state()[0], -1.2);
  EXPECT_EQ(env.state()[1], 0.0);
}

TEST(MountainCarTest, ActionOutOfRange) {
  MountainCar env(env_spec("MountainCar-v0"));
  try {
    env.step(3);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "MountainCar-v0: action 3 is out of range [0, 3)");
  }
}

}  // namespace
}  // namespace batchirl
