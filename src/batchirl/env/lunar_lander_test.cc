// LunarLander-v3 (env/lunar_lander.h) against Gymnasium's lunar_lander.py: the spec, the seeded
// terrain (numpy's draws), the engines' impulses and gravity through momentum, the terminal
// rewards, the time limit, state round trips, bad input, and the return statistics of Gymnasium's
// heuristic lander and of random play.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/env/env.h"

#ifndef BATCHIRL_WITH_BOX2D
#define BATCHIRL_WITH_BOX2D 0  // CMake defines it to 1 here when the Box2D envs are built
#endif

#if BATCHIRL_WITH_BOX2D
#include "batchirl/env/lunar_lander.h"
#endif

namespace batchirl {
namespace {

#if !BATCHIRL_WITH_BOX2D

TEST(LunarLanderTest, NotBuilt) {
  EXPECT_THROW(make_env("LunarLander-v3"), Error);
  GTEST_SKIP() << "built without Box2D (BATCHIRL_WITH_BOX2D off: apt-get install libbox2d-dev and "
                  "reconfigure); LunarLander-v3 is not registered";
}

#else

using LL = LunarLander;
constexpr int kX = LL::kChunks;  // first lander value in state()

LL make_lander() { return LL(env_spec("LunarLander-v3")); }

// Σ m v over the lander and both legs, from state() (Box2D's velocities) and the masses.
std::array<double, 2> momentum(const LL& env) {
  const double leg_mass = 1.0 * (2 * LL::kLegW / LL::kScale) * (2 * LL::kLegH / LL::kScale);
  const auto s = env.state();
  std::array<double, 2> p{};
  for (int b = 0; b < 3; ++b) {
    const double m = b == 0 ? env.lander_mass() : leg_mass;
    p[0] += m * s[kX + 6 * b + 3];
    p[1] += m * s[kX + 6 * b + 4];
  }
  return p;
}

double total_mass(const LL& env) {
  return env.lander_mass() + 2 * (2 * LL::kLegW / LL::kScale) * (2 * LL::kLegH / LL::kScale);
}

TEST(LunarLanderTest, Spec) {
  const EnvSpec s = env_spec("LunarLander-v3");
  EXPECT_EQ(s.obs_dim, 8);
  EXPECT_EQ(s.state_dim, 33);
  EXPECT_EQ(s.action_space, ActionSpace::discrete(4));
  EXPECT_EQ(s.max_episode_steps, 1000);
  EXPECT_EQ(s.reward_threshold, 200.0);
  // v3's Box: ±2.5 position, ±10 velocity, ±2π angle, ±10 angular velocity, contacts in [0, 1].
  EXPECT_EQ(s.obs_low, (std::vector<float>{-2.5f, -2.5f, -10.f, -10.f, -6.2831855f, -10.f, 0, 0}));
  EXPECT_EQ(s.obs_high, (std::vector<float>{2.5f, 2.5f, 10.f, 10.f, 6.2831855f, 10.f, 1, 1}));
}

// Terrain for seeds 0 and 42 as numpy computes it (np.random.default_rng(seed).uniform(0, H/2,
// 12), the helipad's five set to H/4, then 0.33 × the three neighbours with h[-1] = h[11]).
TEST(LunarLanderTest, TerrainIsNumpysDraws) {
  const std::array<double, 11> want0 = {2.0008711827620402, 2.0849882350473425, 1.783672522940143,
                                        2.2901417526596286, 3.3000000000000003, 3.3000000000000003,
                                        3.3000000000000003, 3.395974981223931,  4.353134313557021,
                                        5.048012132624392,  3.858061851774787};
  const std::array<double, 11> want42 = {4.707118849744559,  4.557151298082677,  3.954447991259557,
                                         4.088915423805042,  3.3000000000000003, 3.3000000000000003,
                                         3.3000000000000003, 2.481849991886201,  2.372699055256449,
                                         2.0884547085681273, 3.8454876921488506};
  LL env = make_lander();
  env.reset(0);
  for (int i = 0; i < 11; ++i) EXPECT_EQ(env.terrain()[i], want0[i]) << i;
  env.reset(42);
  for (int i = 0; i < 11; ++i) EXPECT_EQ(env.terrain()[i], want42[i]) << i;
  EXPECT_DOUBLE_EQ(env.helipad_x1(), 8.0);
  EXPECT_DOUBLE_EQ(env.helipad_x2(), 12.0);
  EXPECT_EQ(env.elapsed_steps(), 0);
}

// After reset (one step of 1/50 s with the push applied), the system's momentum is the push's
// impulse plus gravity's: the push (714.8, −932.8) for seed 0 as numpy draws it.
TEST(LunarLanderTest, ResetAppliesTheSeededPush) {
  LL env = make_lander();
  env.reset(0);
  const double dt = 1.0 / LL::kFps, m = total_mass(env);
  const auto p = momentum(env);
  EXPECT_NEAR(p[0], 714.8085531751387 * dt, 1e-3 * std::abs(p[0]));
  EXPECT_NEAR(p[1], -932.8288493890713 * dt + m * LL::kGravity * dt, 1e-3 * std::abs(p[1]));
  // The observation is the v3 formula of the bodies' state.
  const auto s = env.state();
  const auto o = env.observation();
  EXPECT_FLOAT_EQ(o[0], static_cast<float>((s[kX] - 10.0) / 10.0));
  EXPECT_FLOAT_EQ(o[1],
                  static_cast<float>((s[kX + 1] - (LL::kHelipadY + 18.0 / 30)) / (LL::kH / 2)));
  EXPECT_FLOAT_EQ(o[2], static_cast<float>(s[kX + 3] * 10.0 / 50));
  EXPECT_FLOAT_EQ(o[3], static_cast<float>(s[kX + 4] * (LL::kH / 2) / 50));
  EXPECT_FLOAT_EQ(o[4], static_cast<float>(s[kX + 2]));
  EXPECT_FLOAT_EQ(o[5], static_cast<float>(20.0 * s[kX + 5] / 50));
  EXPECT_EQ(o[6], 0.0f);
  EXPECT_EQ(o[7], 0.0f);
}

// The lander's mass is density 5 × the polygon's area (shoelace), so the hull is Gymnasium's.
TEST(LunarLanderTest, HullMass) {
  const double poly[6][2] = {{-14, 17}, {-17, 0}, {-17, -10}, {17, -10}, {17, 0}, {14, 17}};
  double area2 = 0;
  for (int i = 0; i < 6; ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % 6];
    area2 += a[0] * b[1] - b[0] * a[1];
  }
  const double area = std::abs(area2) / 2 / (30.0 * 30.0);
  LL env = make_lander();
  env.reset(3);
  EXPECT_NEAR(env.lander_mass(), 5.0 * area, 1e-5);
}

// Gravity: in free flight the system loses M g dt of vertical momentum per step (joint impulses
// are internal), and the horizontal momentum is kept.
TEST(LunarLanderTest, FreeFallUnderGravity) {
  LL env = make_lander();
  env.reset(7);
  const double m = total_mass(env);
  auto before = momentum(env);
  for (int k = 0; k < 10; ++k) {
    const StepResult r = env.step(0);
    ASSERT_FALSE(r.terminated);
    const auto after = momentum(env);
    EXPECT_NEAR(after[1] - before[1], m * LL::kGravity / LL::kFps, 1e-4) << k;
    EXPECT_NEAR(after[0] - before[0], 0.0, 1e-4) << k;
    before = after;
  }
}

// The engines: from one state, the momentum after a firing step minus that after a no-op step
// is the engine's impulse, computed from the angle and the two dispersion draws (numpy's 17th
// and 18th after reset(seed): 12 heights, the push's two, reset's own step's two).
TEST(LunarLanderTest, EngineImpulses) {
  for (int action : {1, 2, 3}) {
    LL noop = make_lander(), fire = make_lander();
    noop.reset(11);
    fire.reset(11);
    const double angle = fire.state()[kX + 2];
    Pcg64 draws(SeedSequence(uint64_t{11}));
    for (int i = 0; i < 16; ++i) draws.uniform();
    const double d0 = draws.uniform(-1.0, 1.0) / 30, d1 = draws.uniform(-1.0, 1.0) / 30;
    const double tip0 = std::sin(angle), tip1 = std::cos(angle), side0 = -tip1, side1 = tip0;
    double ox, oy, power;
    if (action == 2) {
      ox = tip0 * (4.0 / 30 + 2 * d0) + side0 * d1;
      oy = -tip1 * (4.0 / 30 + 2 * d0) - side1 * d1;
      power = 13.0;
    } else {
      const double dir = action - 2;
      ox = tip0 * d0 + side0 * (3 * d1 + dir * 12.0 / 30);
      oy = -tip1 * d0 - side1 * (3 * d1 + dir * 12.0 / 30);
      power = 0.6;
    }
    const StepResult rn = noop.step(0), rf = fire.step(action);
    const auto pn = momentum(noop), pf = momentum(fire);
    EXPECT_NEAR(pf[0] - pn[0], -ox * power, 2e-4) << action;
    EXPECT_NEAR(pf[1] - pn[1], -oy * power, 2e-4) << action;
    // Fuel: the reward differs by the shaping change and the engine's cost.
    EXPECT_FALSE(rf.terminated);
    EXPECT_NE(rf.reward, rn.reward);
  }
  // A side engine turns the lander: left (1) and right (3) spin it in opposite directions.
  LL left = make_lander(), right = make_lander();
  left.reset(5);
  right.reset(5);
  const double w0 = left.state()[kX + 5];
  for (int k = 0; k < 5; ++k) {
    left.step(1);
    right.step(3);
  }
  EXPECT_LT((left.state()[kX + 5] - w0) * (right.state()[kX + 5] - w0), 0.0);
}

// Doing nothing, the lander falls and hits the ground hard: −100, terminated, the body touched.
TEST(LunarLanderTest, CrashIsMinus100) {
  int crashes = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    LL env = make_lander();
    env.reset(seed);
    StepResult r;
    int t = 0;
    do {
      r = env.step(0);
      ++t;
    } while (!r.terminated && t < 1000);
    ASSERT_TRUE(r.terminated) << seed;
    EXPECT_EQ(r.reward, -100.0) << seed;
    crashes += env.game_over();
    EXPECT_TRUE(env.game_over() || std::abs(env.observation()[0]) >= 1.0f) << seed;
  }
  EXPECT_GE(crashes, 5);
}

// |x| ≥ 1 (out of the viewport) ends the episode with −100 without a crash.
TEST(LunarLanderTest, LeavingTheViewportIsMinus100) {
  LL env = make_lander();
  env.reset(2);
  std::vector<double> s(env.state().begin(), env.state().end());
  for (int b = 0; b < 3; ++b) s[kX + 6 * b] += 10.5;  // x = 20.5 of the 20-wide viewport
  env.set_state(s, 4);
  EXPECT_EQ(env.elapsed_steps(), 4);
  const StepResult r = env.step(0);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, -100.0);
  EXPECT_FALSE(env.game_over());
}

TEST(LunarLanderTest, TruncatedAtTheTimeLimit) {
  LL env = make_lander();
  env.reset(2);
  std::vector<double> s(env.state().begin(), env.state().end());
  env.set_state(s, 998);
  EXPECT_FALSE(env.step(0).truncated);
  EXPECT_TRUE(env.step(0).truncated);
}

TEST(LunarLanderTest, DeterministicAndReseedable) {
  LL a = make_lander(), b = make_lander();
  a.reset(9);
  b.reset(9);
  for (int t = 0; t < 200; ++t) {
    const int act = t % 4;
    const StepResult ra = a.step(act), rb = b.step(act);
    ASSERT_EQ(ra.reward, rb.reward) << t;
    for (int i = 0; i < 8; ++i) ASSERT_EQ(a.observation()[i], b.observation()[i]) << t;
    if (ra.terminated) break;
  }
  // reset() continues the generator: another terrain than reset(9)'s.
  a.reset(9);
  const std::vector<double> first(a.terrain().begin(), a.terrain().end());
  a.reset();
  const std::vector<double> second(a.terrain().begin(), a.terrain().end());
  EXPECT_NE(first, second);
}

// set_state gives back the same state and observation; stepping on agrees with the original to
// within the solver's warm-start difference.
TEST(LunarLanderTest, SetStateRoundTrip) {
  LL a = make_lander(), b = make_lander();
  a.reset(4);
  b.reset(4);
  for (int t = 0; t < 30; ++t) a.step(t % 3 == 0 ? 2 : 0);
  const std::vector<double> s(a.state().begin(), a.state().end());
  b.set_state(s, 30);
  for (int i = 0; i < LL::kStateDim; ++i) EXPECT_EQ(b.state()[i], s[i]) << i;
  for (int i = 0; i < 8; ++i) EXPECT_EQ(b.observation()[i], a.observation()[i]) << i;
  // b's generator is at reset's position, a's 30 steps further: give b a's draws.
  LL c = make_lander();
  c.reset(4);
  for (int t = 0; t < 30; ++t) c.step(t % 3 == 0 ? 2 : 0);
  c.set_state(s, 30);
  a.step(2);
  c.step(2);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(c.observation()[i], a.observation()[i], 1e-3) << i;
}

TEST(LunarLanderTest, BadInput) {
  LL env = make_lander();
  env.reset(0);
  EXPECT_THROW(env.step(4), Error);
  EXPECT_THROW(env.step(-1), Error);
  const float box[1] = {0.5f};
  EXPECT_THROW(env.step(ActionView::box(box)), Error);
  std::vector<double> s(env.state().begin(), env.state().end());
  EXPECT_THROW(env.set_state(std::span(s).first(10)), Error);
  s[kX] = std::nan("");
  EXPECT_THROW(env.set_state(s), Error);
  EXPECT_THROW(lunar_lander_heuristic(std::vector<float>(7, 0.0f)), Error);
}

double episode_return(LL& env, uint64_t seed, bool heuristic, Pcg64& action_rng, int* steps,
                      double* last_reward) {
  env.reset(seed);
  double total = 0;
  for (int t = 0;; ++t) {
    const int a = heuristic ? lunar_lander_heuristic(env.observation())
                            : static_cast<int>(action_rng.uniform() * 4);
    const StepResult r = env.step(a);
    total += r.reward;
    if (r.terminated || r.truncated) {
      *steps = t + 1;
      *last_reward = r.reward;
      return total;
    }
  }
}

// Gymnasium's heuristic solves the task: its own test asks > 100 at seed 1; over 100 seeds the
// mean is above the 200 "solved" threshold, and most episodes end by landing (+100, asleep).
TEST(LunarLanderTest, HeuristicLanderSolvesIt) {
  LL env = make_lander();
  Pcg64 unused(uint64_t{0});
  int steps;
  double last;
  EXPECT_GT(episode_return(env, 1, true, unused, &steps, &last), 100.0);
  std::vector<double> returns;
  int landed = 0;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    returns.push_back(episode_return(env, seed, true, unused, &steps, &last));
    landed += last == 100.0;
  }
  const double mean = std::accumulate(returns.begin(), returns.end(), 0.0) / returns.size();
  std::printf("heuristic lander, seeds 0..99: mean return %.1f, %d landed\n", mean, landed);
  EXPECT_GT(mean, 200.0);
  EXPECT_GE(landed, 80);
}

// Random play crashes within about 100 steps with a return near −180 (the figure usually
// reported for Gymnasium's LunarLander).
TEST(LunarLanderTest, RandomPlayReturn) {
  LL env = make_lander();
  Pcg64 actions(uint64_t{123});
  double sum = 0, sum_steps = 0;
  const int n = 200;
  for (int e = 0; e < n; ++e) {
    int steps;
    double last;
    sum += episode_return(env, 1000 + e, false, actions, &steps, &last);
    sum_steps += steps;
  }
  std::printf("random play, %d episodes: mean return %.1f, %.1f steps\n", n, sum / n,
              sum_steps / n);
  EXPECT_GT(sum / n, -300.0);
  EXPECT_LT(sum / n, -100.0);
  EXPECT_GT(sum_steps / n, 60.0);
  EXPECT_LT(sum_steps / n, 150.0);
}

#endif

}  // namespace
}  // namespace batchirl
