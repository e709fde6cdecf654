// Reacher-v5 (env/reacher.h) against the published facts of Gymnasium's reacher_v5.py and
// reacher.xml: layout, kinematics, start distribution, reward, time limit, seeding, bad actions,
// and a random policy's return.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/env/env.h"

#ifndef BATCHIRL_WITH_MUJOCO
#define BATCHIRL_WITH_MUJOCO 0  // CMake defines it to 1 here when the MuJoCo envs are built
#endif

#if BATCHIRL_WITH_MUJOCO
#include "batchirl/env/reacher.h"
#endif

namespace batchirl {
namespace {

#if !BATCHIRL_WITH_MUJOCO

TEST(ReacherTest, NotBuilt) {
  EXPECT_THROW(make_env("Reacher-v5"), Error);
  GTEST_SKIP() << "built without MuJoCo (BATCHIRL_WITH_MUJOCO off: apt-get install libmujoco-dev "
                  "and reconfigure); Reacher-v5 is not registered";
}

#else

Reacher make_reacher() { return Reacher(env_spec("Reacher-v5")); }

StepResult step2(Reacher& env, float a0, float a1) {
  const float a[2] = {a0, a1};
  return env.step(ActionView::box(a));
}

TEST(ReacherTest, RegisteredAsBoxEnv) {
  auto env = make_env("Reacher-v5");
  ASSERT_NE(dynamic_cast<Reacher*>(env.get()), nullptr);
  EXPECT_EQ(env->spec().action_space.describe(), "Box(-1, 1, (2,))");
  EXPECT_EQ(env->observation().size(), 10u);
  EXPECT_EQ(env->state().size(), 8u);
}

// Forward kinematics: fingertip = (0.1 cos θ1 + 0.11 cos(θ1 + θ2), 0.1 sin θ1 + 0.11 sin(θ1 + θ2)),
// the target where its slide joints put it; the observation is laid out as v5's _get_obs.
TEST(ReacherTest, ObservationLayoutAndForwardKinematics) {
  Reacher env = make_reacher();
  const double angles[][2] = {{0, 0}, {0.5, -1.2}, {3.0, 2.9}, {-2.0, 0.3}, {10.0, -2.5}};
  for (const auto& th : angles) {
    const double s[8] = {th[0], th[1], 0.13, -0.07, 0.4, -0.3, 0, 0};
    env.set_state(s);
    const double fx = 0.1 * std::cos(th[0]) + 0.11 * std::cos(th[0] + th[1]);
    const double fy = 0.1 * std::sin(th[0]) + 0.11 * std::sin(th[0] + th[1]);
    EXPECT_NEAR(env.fingertip()[0], fx, 1e-12) << th[0] << " " << th[1];
    EXPECT_NEAR(env.fingertip()[1], fy, 1e-12) << th[0] << " " << th[1];
    EXPECT_NEAR(env.target()[0], 0.13, 1e-15);
    EXPECT_NEAR(env.target()[1], -0.07, 1e-15);
    const auto o = env.observation();
    const double want[10] = {
        std::cos(th[0]), std::cos(th[1]), std::sin(th[0]), std::sin(th[1]), 0.13, -0.07, 0.4, -0.3,
        fx - 0.13,       fy + 0.07};
    for (int i = 0; i < 10; ++i) EXPECT_NEAR(o[i], want[i], 1e-6) << "obs " << i;
    for (int i = 0; i < 8; ++i) EXPECT_EQ(env.state()[i], s[i]);
  }
}

// reset_model: arm qpos U(−0.1, 0.1), goal uniform in the disc of radius 0.2 (rejection), arm
// qvel U(−0.005, 0.005), target qvel 0.
TEST(ReacherTest, StartDistribution) {
  Reacher env = make_reacher();
  const int n = 2000;
  double sum_gx = 0, sum_gx2 = 0, sum_r2 = 0, max_q = 0, max_v = 0;
  for (int k = 0; k < n; ++k) {
    env.reset(static_cast<uint64_t>(k));
    const auto s = env.state();
    max_q = std::max({max_q, std::abs(s[0]), std::abs(s[1])});
    max_v = std::max({max_v, std::abs(s[4]), std::abs(s[5])});
    const double r2 = s[2] * s[2] + s[3] * s[3];
    ASSERT_LT(r2, 0.04) << "seed " << k;
    EXPECT_EQ(s[6], 0.0);
    EXPECT_EQ(s[7], 0.0);
    EXPECT_EQ(env.elapsed_steps(), 0);
    sum_gx += s[2];
    sum_gx2 += s[2] * s[2];
    sum_r2 += r2;
  }
  EXPECT_LT(max_q, 0.1);
  EXPECT_GT(max_q, 0.099);
  EXPECT_LT(max_v, 0.005);
  EXPECT_GT(max_v, 0.00495);
  // Uniform on the disc of radius R: E x = 0, E x² = R²/4 = 0.01, E r² = R²/2 = 0.02. Standard
  // errors at n = 2000: 0.0022 for the mean, ~0.0002 for E x², ~0.0003 for E r².
  EXPECT_NEAR(sum_gx / n, 0.0, 0.008);
  EXPECT_NEAR(sum_gx2 / n, 0.01, 0.0008);
  EXPECT_NEAR(sum_r2 / n, 0.02, 0.0012);
}

// The start state follows Gymnasium's draws exactly: Pcg64(SeedSequence(seed)) is numpy's PCG64,
// and reset_model draws 4 qpos, then goal pairs until inside the disc, then 4 qvel.
TEST(ReacherTest, StartStateUsesGymnasiumsDrawOrder) {
  Reacher env = make_reacher();
  for (uint64_t seed : {0ull, 1ull, 42ull, 123456789ull}) {
    env.reset(seed);
    Pcg64 r(seed);
    double q[4], gx, gy, v[4];
    for (double& x : q) x = r.uniform(-0.1, 0.1);
    do {
      gx = r.uniform(-0.2, 0.2);
      gy = r.uniform(-0.2, 0.2);
    } while (!(std::sqrt(gx * gx + gy * gy) < 0.2));
    for (double& x : v) x = r.uniform(-0.005, 0.005);
    const double want[8] = {q[0], q[1], gx, gy, v[0], v[1], 0, 0};
    for (int i = 0; i < 8; ++i) EXPECT_EQ(env.state()[i], want[i]) << seed << " " << i;
  }
}

// reward = −‖fingertip − target‖ after the step − Σ a² (of the action as given); the physics
// sees the action clipped to ctrlrange.
TEST(ReacherTest, RewardIsDistanceAfterStepPlusControlCost) {
  Reacher env = make_reacher();
  Reacher twin = make_reacher();
  env.reset(7);
  twin.reset(7);
  for (int t = 0; t < 10; ++t) {
    const float a0 = 0.3f - 0.1f * t, a1 = -0.8f + 0.05f * t;
    const StepResult r = step2(env, a0, a1);
    const double dx = env.fingertip()[0] - env.target()[0];
    const double dy = env.fingertip()[1] - env.target()[1];
    const double ctrl = double{a0} * a0 + double{a1} * a1;
    EXPECT_DOUBLE_EQ(r.reward, -std::sqrt(dx * dx + dy * dy) - ctrl) << t;
    EXPECT_FLOAT_EQ(env.observation()[8], static_cast<float>(dx));
    EXPECT_FLOAT_EQ(env.observation()[9], static_cast<float>(dy));
    twin.step(ActionView::box(std::vector<float>{a0, a1}));
  }
  // Out-of-range values move the arm as the clipped action does but pay their full square.
  const StepResult big = step2(env, 5.0f, -3.0f);
  const StepResult clipped = step2(twin, 1.0f, -1.0f);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(env.state()[i], twin.state()[i]) << i;
  EXPECT_NEAR(big.reward - clipped.reward, -(25.0 + 9.0) + 2.0, 1e-12);
}

// The motors move the arm (gear 200 against armature 1 and damping 1), joint0 turns freely,
// joint1 stops near its limit of 3 rad (a soft MuJoCo constraint, default solref/solimp: at full
// torque it gives way by about 0.2 rad; unlimited, the joint would turn through hundreds of
// radians in these 4 s), and the target does not move.
TEST(ReacherTest, DynamicsAndJointLimit) {
  Reacher env = make_reacher();
  const double start[8] = {0, 0, 0.1, 0.1, 0, 0, 0, 0};
  env.set_state(start);
  step2(env, 1.0f, 0.0f);
  EXPECT_GT(env.state()[0], 0.0);
  EXPECT_GT(env.state()[4], 1.0);  // rad/s after 0.02 s of 200 N·m on ~1 kg·m²
  double max_theta2 = 0;
  for (int t = 0; t < 200; ++t) {
    step2(env, 1.0f, 1.0f);
    max_theta2 = std::max(max_theta2, env.state()[1]);
  }
  EXPECT_GT(env.state()[0], 6.3);  // more than a full turn: joint0 is unlimited
  EXPECT_GT(max_theta2, 2.9);
  EXPECT_LT(max_theta2, 3.5);
  EXPECT_GT(env.state()[1], 2.9);  // held against the limit
  EXPECT_LT(env.state()[1], 3.4);
  EXPECT_EQ(env.state()[2], 0.1);
  EXPECT_EQ(env.state()[3], 0.1);
  EXPECT_EQ(env.state()[6], 0.0);
}

TEST(ReacherTest, TruncatedAfter50StepsNeverTerminated) {
  Reacher env = make_reacher();
  env.reset(3);
  for (int t = 1; t <= 55; ++t) {
    const StepResult r = step2(env, 0.5f, -0.5f);
    EXPECT_FALSE(r.terminated) << t;
    EXPECT_EQ(r.truncated, t >= 50) << t;
    EXPECT_EQ(env.elapsed_steps(), t);
  }
  env.reset();
  EXPECT_EQ(env.elapsed_steps(), 0);
  const double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  env.set_state(s, 49);
  EXPECT_TRUE(step2(env, 0, 0).truncated);
}

TEST(ReacherTest, SeededResetsAreReproducible) {
  auto run = [](uint64_t seed) {
    Reacher env = make_reacher();
    env.reset(seed);
    std::vector<double> trace(env.state().begin(), env.state().end());
    Pcg64 actions(99);
    for (int t = 0; t < 50; ++t) {
      const float a[2] = {static_cast<float>(actions.uniform(-1, 1)),
                          static_cast<float>(actions.uniform(-1, 1))};
      trace.push_back(env.step(ActionView::box(a)).reward);
      trace.insert(trace.end(), env.state().begin(), env.state().end());
    }
    env.reset();  // continues the generator of reset(seed)
    trace.insert(trace.end(), env.state().begin(), env.state().end());
    return trace;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
  Reacher a = make_reacher(), b = make_reacher();
  a.reset(11);
  a.reset();
  b.reset(11);
  EXPECT_NE(std::vector<double>(a.state().begin(), a.state().end()),
            std::vector<double>(b.state().begin(), b.state().end()));
  // Never seeded: as if seeded with 0.
  Reacher c = make_reacher(), d = make_reacher();
  c.reset();
  d.reset(0);
  EXPECT_EQ(std::vector<double>(c.state().begin(), c.state().end()),
            std::vector<double>(d.state().begin(), d.state().end()));
}

TEST(ReacherTest, BadActionsAreErrors) {
  Reacher env = make_reacher();
  env.reset(0);
  const std::vector<float> state_before(env.observation().begin(), env.observation().end());
  auto message = [&](ActionView a) {
    try {
      env.step(a);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const float nan = std::nanf("");
  const float inf = std::numeric_limits<float>::infinity();
  const float one[1] = {0.5f}, three[3] = {0, 0, 0}, with_nan[2] = {nan, 0}, with_inf[2] = {0, inf};
  EXPECT_EQ(message(ActionView::box(one)),
            "Reacher-v5: action [0.5] is not 2 finite values (the action space is "
            "Box(-1, 1, (2,)))");
  EXPECT_NE(message(ActionView::box(three)).find("is not 2 finite values"), std::string::npos);
  EXPECT_NE(message(ActionView::box(with_nan)).find("is not 2 finite values"), std::string::npos);
  EXPECT_NE(message(ActionView::box(with_inf)).find("is not 2 finite values"), std::string::npos);
  EXPECT_EQ(message(ActionView::discrete(1)),
            "Reacher-v5: action 1 is not 2 finite values (the action space is Box(-1, 1, (2,)))");
  EXPECT_EQ(env.elapsed_steps(), 0);
  EXPECT_EQ(std::vector<float>(env.observation().begin(), env.observation().end()), state_before);
  const double short_state[4] = {0, 0, 0, 0};
  EXPECT_THROW(env.set_state(short_state), Error);
  const double nan_state[8] = {0, 0, 0, 0, std::nan(""), 0, 0, 0};
  EXPECT_THROW(env.set_state(nan_state), Error);
}

// A uniformly random policy (Gymnasium's action_space.sample()): the control cost has
// expectation exactly −50 · 2 · E[a²] = −100/3 per episode; the distance term comes from the
// dynamics. The commonly quoted random return of Reacher (v2 to v5) is about −43 (e.g. the
// random-policy baselines of MuJoCo benchmark tables); over 200 episodes the standard error here
// is about 0.3, so ±1.5 around −43 is the tolerance.
TEST(ReacherTest, RandomPolicyReturnNearPublishedValue) {
  Reacher env = make_reacher();
  Pcg64 actions(2024);
  const int episodes = 200;
  double total = 0, total_ctrl = 0;
  for (int k = 0; k < episodes; ++k) {
    env.reset(static_cast<uint64_t>(k));
    StepResult r;
    int steps = 0;
    while (!r.truncated) {
      const float a[2] = {static_cast<float>(actions.uniform(-1, 1)),
                          static_cast<float>(actions.uniform(-1, 1))};
      r = env.step(ActionView::box(a));
      total += r.reward;
      total_ctrl -= double{a[0]} * a[0] + double{a[1]} * a[1];
      ++steps;
    }
    ASSERT_EQ(steps, 50);
  }
  const double mean = total / episodes, ctrl = total_ctrl / episodes;
  EXPECT_NEAR(ctrl, -100.0 / 3.0, 0.7);
  EXPECT_NEAR(mean, -43.0, 1.5) << "distance part " << mean - ctrl;
  // The distance part alone: the fingertip wanders at ~0.2 from a target ~0.13 from the centre.
  EXPECT_GT(mean - ctrl, -15.0);
  EXPECT_LT(mean - ctrl, -6.0);
}

#endif  // BATCHIRL_WITH_MUJOCO

}  // namespace
}  // namespace batchirl
