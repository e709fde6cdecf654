#include "batchirl/env/hypercube_nav.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

HypercubeNav make(const HypercubeNavConfig& c) {
  return HypercubeNav(HypercubeNav::make_spec("test", c), c);
}

std::vector<double> state_of(const Env& env) { return {env.state().begin(), env.state().end()}; }

TEST(HypercubeNav, DynamicsMoveOneGroupOfAxesByOneStepAndClip) {
  HypercubeNav env = make({.dim = 5, .slip = 0.0});
  env.reset(0);
  EXPECT_EQ(state_of(env), (std::vector<double>{0, 0, 0, 0, 0}));
  StepResult r = env.step(HypercubeNav::kRight);  // group A = coordinates 0, 1, 2
  EXPECT_EQ(r.reward, -1.0);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(state_of(env), (std::vector<double>{0.1, 0.1, 0.1, 0, 0}));
  env.step(HypercubeNav::kUp);  // group B = coordinates 3, 4
  EXPECT_EQ(state_of(env), (std::vector<double>{0.1, 0.1, 0.1, 0.1, 0.1}));
  env.step(HypercubeNav::kDown);
  env.step(HypercubeNav::kDown);  // clipped at 0
  env.step(HypercubeNav::kLeft);
  EXPECT_EQ(state_of(env), (std::vector<double>{0, 0, 0, 0, 0}));
  // The observation is the state (no noise configured).
  for (int i = 0; i < 5; ++i) EXPECT_EQ(env.observation()[i], 0.0f);
  // One step short of the corner, then the goal: terminated, and clipped at 1 beyond.
  env.set_state(std::vector<double>{1, 1, 1, 0.9, 0.9});
  EXPECT_FALSE(env.step(HypercubeNav::kRight).terminated);
  EXPECT_EQ(env.state()[0], 1.0);
  r = env.step(HypercubeNav::kUp);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(state_of(env), (std::vector<double>{1, 1, 1, 1, 1}));
  EXPECT_NEAR(env.observation()[4], 1.0f, 0);
}

TEST(HypercubeNav, TimeLimitTruncatesAtOneHundredSteps) {
  HypercubeNav env = make({.dim = 2});
  env.reset(1);
  StepResult r;
  for (int t = 0; t < 100; ++t) {
    ASSERT_FALSE(r.truncated) << t;
    r = env.step(HypercubeNav::kLeft);
  }
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(env.spec().max_episode_steps, 100);
}

// With slip 0.1 a uniform random action replaces the chosen one, so "right" from the middle
// goes elsewhere with probability 0.1·3/4 = 0.075 and each other way with 0.025.
TEST(HypercubeNav, SlipRateMatchesItsProbability) {
  HypercubeNav env = make({.dim = 4, .slip = 0.1});
  env.reset(5);
  const std::vector<double> mid{0.5, 0.5, 0.5, 0.5};
  const int n = 40000;
  int not_right = 0, left = 0;
  for (int i = 0; i < n; ++i) {
    env.set_state(mid);
    env.step(HypercubeNav::kRight);
    if (env.count_a() != 6 || env.count_b() != 5) ++not_right;
    if (env.count_a() == 4) ++left;
  }
  const double p = static_cast<double>(not_right) / n, sd = std::sqrt(0.075 * 0.925 / n);
  EXPECT_NEAR(p, 0.075, 4 * sd);
  EXPECT_NEAR(static_cast<double>(left) / n, 0.025, 4 * std::sqrt(0.025 * 0.975 / n));
  // And never without slip.
  HypercubeNav exact = make({.dim = 4, .slip = 0.0});
  exact.reset(5);
  for (int i = 0; i < 1000; ++i) {
    exact.set_state(mid);
    exact.step(HypercubeNav::kRight);
    ASSERT_EQ(exact.count_a(), 6);
  }
}

// Runs the hand-crafted expert to the goal; returns the steps taken (100 if never reached).
int expert_episode(HypercubeNav& env, uint64_t seed, std::vector<int>* actions = nullptr) {
  env.reset(seed);
  for (int t = 1; t <= 100; ++t) {
    const int a = hypercube_expert_action(env);
    if (actions) actions->push_back(a);
    if (env.step(a).terminated) return t;
  }
  return 100;
}

TEST(HypercubeNav, ExpertAlternatesRightAndUpAndReachesTheGoal) {
  HypercubeNav exact = make({.dim = 50, .slip = 0.0});
  std::vector<int> actions;
  EXPECT_EQ(expert_episode(exact, 0, &actions), 20);
  EXPECT_EQ(exact.expert_steps_without_slip(), 20);
  for (std::size_t t = 0; t < actions.size(); ++t)
    EXPECT_EQ(actions[t], t % 2 == 0 ? HypercubeNav::kRight : HypercubeNav::kUp) << t;
  // With slips (0.1): expected progress 0.9 a step (a slip goes back half the time, on
  // average), so about 20/0.9 = 22.2 steps; every episode reaches the goal.
  HypercubeNav env = make({.dim = 5});
  double sum = 0;
  const int episodes = 2000;
  for (int e = 0; e < episodes; ++e) {
    const int t = expert_episode(env, 100 + e);
    ASSERT_LT(t, 100) << e;
    ASSERT_GE(t, 20);
    sum += t;
  }
  EXPECT_NEAR(sum / episodes, 22.2, 0.6);
  EXPECT_DOUBLE_EQ(normalized_time_to_goal(33.0, 22.0), 1.5);
  EXPECT_THROW(normalized_time_to_goal(1.0, 0.0), Error);
}

TEST(HypercubeNav, ObservationNoiseIsIsotropicWithTheConfiguredScale) {
  for (double delta : {0.01, 1.0}) {
    auto env =
        make_env(delta == 1.0 ? "HypercubeNav-d50-Noise1-v0" : "HypercubeNav-d50-Noise0.01-v0");
    env->reset(3);
    double sum = 0, sq = 0, cross = 0;
    int n = 0;
    for (int t = 0; t < 400; ++t) {
      env->step(t % 4);
      for (int i = 0; i < 50; ++i) {
        const double e = env->observation()[i] - env->state()[i];
        sum += e;
        sq += e * e;
        if (i > 0) cross += e * (env->observation()[i - 1] - env->state()[i - 1]);
        ++n;
      }
    }
    const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
    EXPECT_NEAR(mean, 0, 5 * delta / std::sqrt(n)) << delta;
    EXPECT_NEAR(sd, delta, 0.03 * delta) << delta;
    EXPECT_NEAR(cross / n / (delta * delta), 0, 0.05) << delta;  // independent dimensions
  }
  // The noise-free variant observes the state exactly.
  auto clean = make_env("HypercubeNav-d50-v0");
  clean->reset(3);
  clean->step(0);
  for (int i = 0; i < 50; ++i)
    EXPECT_EQ(clean->observation()[i], static_cast<float>(clean->state()[i]));
}

TEST(HypercubeNav, NuisanceIsNearConstantWithinAnEpisodeAndRedrawnAtReset) {
  auto env = make_env("HypercubeNav-d5-Nuisance-v0");
  ASSERT_EQ(env->spec().obs_dim, 10);
  env->reset(11);
  std::vector<double> base(env->state().begin() + 5, env->state().end());
  double sq = 0;
  int n = 0;
  for (int t = 0; t < 50; ++t) {
    env->step(t % 2);
    for (int k = 0; k < 5; ++k) {
      EXPECT_EQ(env->state()[5 + k], base[k]);  // the vector stays during the episode
      const double e = env->observation()[5 + k] - base[k];
      sq += e * e;
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(sq / n), 0.01, 0.002);
  for (double u : base) {
    EXPECT_GE(u, 0);
    EXPECT_LT(u, 1);
  }
  env->reset();
  EXPECT_NE(env->state()[5], base[0]);  // independent of the state, redrawn per episode
}

TEST(HypercubeNav, DeterministicUnderSeed) {
  for (const char* id : {"HypercubeNav-d5-v0", "HypercubeNav-d50-Noise1-v0"}) {
    auto a = make_env(id), b = make_env(id), c = make_env(id);
    a->reset(42);
    b->reset(42);
    c->reset(43);
    bool differs = false;
    for (int t = 0; t < 60; ++t) {
      a->step(t % 4);
      b->step(t % 4);
      c->step(t % 4);
      ASSERT_TRUE(
          std::equal(a->observation().begin(), a->observation().end(), b->observation().begin()))
          << id << " " << t;
      if (!std::equal(a->observation().begin(), a->observation().end(), c->observation().begin()))
        differs = true;
    }
    EXPECT_TRUE(differs) << id;
  }
}

}  // namespace
}  // namespace batchirl
