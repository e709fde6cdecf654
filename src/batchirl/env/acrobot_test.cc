#include "batchirl/env/acrobot.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/env/numpy_float32_trig.h"

namespace batchirl {
namespace {

TEST(AcrobotTest, ZeroTorqueIsTruncatedAtStep500) {
  Acrobot env(env_spec("Acrobot-v1"));
  env.reset(1);
  for (int t = 1; t <= 500; ++t) {
    const StepResult r = env.step(1);
    ASSERT_FALSE(r.terminated);
    EXPECT_EQ(r.reward, -1.0);
    ASSERT_EQ(r.truncated, t == 500) << t;
  }
}

TEST(AcrobotTest, ResetStateIsFloat32WithFloat32Observation) {
  Acrobot env(env_spec("Acrobot-v1"));
  env.reset(7);
  for (int i = 0; i < 4; ++i) {
    const double v = env.state()[i];
    EXPECT_EQ(static_cast<double>(static_cast<float>(v)), v);
    EXPECT_LE(std::fabs(v), 0.1);
  }
  const float t1 = static_cast<float>(env.state()[0]);
  EXPECT_EQ(env.observation()[0], numpy_cos_f32(t1));
  EXPECT_EQ(env.observation()[1], numpy_sin_f32(t1));
  // After a step the observation is float64 cos/sin rounded to float32.
  env.step(2);
  EXPECT_EQ(env.observation()[0], static_cast<float>(std::cos(env.state()[0])));
  EXPECT_EQ(env.observation()[3], static_cast<float>(std::sin(env.state()[1])));
  EXPECT_EQ(env.observation()[5], static_cast<float>(env.state()[3]));
}

TEST(AcrobotTest, GoalRewardIsZeroAndAnglesWrapAndVelocitiesClamp) {
  Acrobot env(env_spec("Acrobot-v1"));
  // Acrobot_edge.csv episode 1: upright start with huge velocities.
  const double s[4] = {3.1, -3.1, 12.5, 28.0};
  env.set_state(s, 499);
  const StepResult r = env.step(2);
  EXPECT_TRUE(r.terminated);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_LE(std::fabs(env.state()[0]), Acrobot::kPi);
  EXPECT_LE(std::fabs(env.state()[1]), Acrobot::kPi);
  EXPECT_EQ(env.state()[3], Acrobot::kMaxVel2);
}

TEST(AcrobotTest, ActionOutOfRange) {
  Acrobot env(env_spec("Acrobot-v1"));
  try {
    env.step(-1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "Acrobot-v1: action -1 is out of range [0, 3)");
  }
  const float three[3] = {0, 0, 0};
  EXPECT_THROW(env.set_state_float32(three), Error);
}

}  // namespace
}  // namespace batchirl
