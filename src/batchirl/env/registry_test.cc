#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/env/env.h"

#ifndef BATCHIRL_WITH_MUJOCO
#define BATCHIRL_WITH_MUJOCO 0  // CMake defines it to 1 here when the MuJoCo envs are built
#endif
#ifndef BATCHIRL_WITH_BOX2D
#define BATCHIRL_WITH_BOX2D 0  // likewise for the Box2D envs
#endif

namespace batchirl {
namespace {

TEST(EnvRegistryTest, IdsAndSpecs) {
  std::vector<std::string> ids = {"CartPole-v0",
                                  "CartPole-v1",
                                  "MountainCar-v0",
                                  "Acrobot-v1",
                                  "Sepsis-Sim-v2",
                                  "HypercubeNav-d5-v0",
                                  "HypercubeNav-d50-v0",
                                  "HypercubeNav-d500-v0",
                                  "HypercubeNav-d50-Noise0.01-v0",
                                  "HypercubeNav-d50-Noise1-v0",
                                  "HypercubeNav-d5-Nuisance-v0"};
  if (BATCHIRL_WITH_BOX2D) ids.push_back("LunarLander-v3");
  if (BATCHIRL_WITH_MUJOCO) ids.push_back("Reacher-v5");
  EXPECT_EQ(env_ids(), ids);
  struct Want {
    const char* id;
    int obs, state, actions, steps;
    double threshold;
  };
  for (const Want& w :
       {Want{"CartPole-v0", 4, 4, 2, 200, 195.0}, Want{"CartPole-v1", 4, 4, 2, 500, 475.0},
        Want{"MountainCar-v0", 2, 2, 3, 200, -110.0}, Want{"Acrobot-v1", 6, 4, 3, 500, -100.0},
        Want{"Sepsis-Sim-v2", 7, 8, 8, 20, 0.0}, Want{"HypercubeNav-d5-v0", 5, 5, 4, 100, 0.0},
        Want{"HypercubeNav-d500-v0", 500, 500, 4, 100, 0.0},
        Want{"HypercubeNav-d50-Noise1-v0", 50, 50, 4, 100, 0.0},
        Want{"HypercubeNav-d5-Nuisance-v0", 10, 10, 4, 100, 0.0}}) {
    const EnvSpec s = env_spec(w.id);
    EXPECT_EQ(s.id, w.id);
    EXPECT_EQ(s.obs_dim, w.obs);
    EXPECT_EQ(s.state_dim, w.state);
    EXPECT_EQ(s.num_actions, w.actions);
    EXPECT_EQ(s.action_space, ActionSpace::discrete(w.actions));
    EXPECT_EQ(s.max_episode_steps, w.steps);
    EXPECT_EQ(s.reward_threshold, w.threshold);
    EXPECT_EQ(s.obs_low.size(), static_cast<std::size_t>(w.obs));
    EXPECT_EQ(s.obs_high.size(), static_cast<std::size_t>(w.obs));
    auto env = make_env(w.id);
    EXPECT_EQ(env->spec().id, w.id);
    EXPECT_EQ(env->spec().action_space, s.action_space);
    EXPECT_EQ(env->observation().size(), static_cast<std::size_t>(w.obs));
    EXPECT_EQ(env->state().size(), static_cast<std::size_t>(w.state));
  }
  EXPECT_EQ(env_spec("CartPole-v1").obs_high[2], 0.41887903f);
  EXPECT_EQ(env_spec("Acrobot-v1").obs_high[5], static_cast<float>(9 * 3.141592653589793));
}

// The registered ids with Discrete actions (all but the MuJoCo Box envs).
std::vector<std::string> discrete_env_ids() {
  std::vector<std::string> ids;
  for (const std::string& id : env_ids())
    if (env_spec(id).action_space.is_discrete()) ids.push_back(id);
  return ids;
}

TEST(EnvRegistryTest, OnlyMujocoEnvsAreBox) {
  for (const std::string& id : env_ids())
    EXPECT_EQ(env_spec(id).action_space.is_box(), id == "Reacher-v5") << id;
#if BATCHIRL_WITH_MUJOCO
  const EnvSpec s = env_spec("Reacher-v5");
  EXPECT_EQ(s.action_space, ActionSpace::box(2, -1, 1));
  EXPECT_EQ(s.num_actions, 0);
  EXPECT_EQ(s.obs_dim, 10);
  EXPECT_EQ(s.state_dim, 8);
  EXPECT_EQ(s.max_episode_steps, 50);
  EXPECT_EQ(s.reward_threshold, -3.75);
#else
  EXPECT_THROW(env_spec("Reacher-v5"), Error);
#endif
}

// num_actions is the Discrete count of action_space (0 for a Box); the two cannot drift apart.
TEST(EnvRegistryTest, NumActionsAndActionSpaceAgree) {
  for (const std::string& id : env_ids()) {
    const EnvSpec s = env_spec(id);
    EXPECT_EQ(s.action_space.n(), s.num_actions) << id;
    if (s.action_space.is_discrete()) {
      EXPECT_GT(s.num_actions, 0) << id;
    }
  }
  EnvSpec spec;
  spec.id = "Toy-v0";
  spec.set_action_space(ActionSpace::box(2, -1, 1));
  EXPECT_EQ(spec.num_actions, 0);
  spec.complete_action_space();  // consistent: unchanged
  EXPECT_EQ(spec.action_space, ActionSpace::box(2, -1, 1));
  spec.set_action_space(ActionSpace::discrete(4));
  EXPECT_EQ(spec.num_actions, 4);
  // A spec that gave only num_actions, as specs did before action spaces.
  EnvSpec old;
  old.num_actions = 3;
  old.complete_action_space();
  EXPECT_EQ(old.action_space, ActionSpace::discrete(3));
  old.num_actions = 2;
  try {
    old.complete_action_space();
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), ": num_actions = 2 disagrees with the action space Discrete(3)");
  }
}

TEST(EnvRegistryTest, DiscreteEnvsRejectBoxAndOutOfRangeActions) {
  for (const std::string& id : discrete_env_ids()) {
    auto env = make_env(id);
    env->reset(0);
    const float force[] = {0.5f};
    try {
      env->step(ActionView::box(force));
      FAIL() << id;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), id + ": got the Box action [0.5], the action space is " +
                                           env->spec().action_space.describe());
    }
    const int n = env->spec().num_actions;
    try {
      env->step(n);
      FAIL() << id;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()),
                fmt::format("{}: action {} is out of range [0, {})", id, n, n));
    }
    EXPECT_THROW(env->step(ActionView::discrete(-1)), Error);
    EXPECT_EQ(env->elapsed_steps(), 0);
    // Both overloads step the same dynamics.
    auto twin = make_env(id);
    twin->reset(0);
    const StepResult a = env->step(n - 1);
    const StepResult b = twin->step(ActionView::discrete(n - 1));
    EXPECT_EQ(a.reward, b.reward);
    EXPECT_TRUE(std::equal(env->state().begin(), env->state().end(), twin->state().begin()));
  }
}

TEST(EnvRegistryTest, UnknownIdListsKnownIds) {
  try {
    make_env("Pendulum-v1");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown environment id 'Pendulum-v1' (known: CartPole-v0, CartPole-v1, "
              "MountainCar-v0, Acrobot-v1, Sepsis-Sim-v2, HypercubeNav-d5-v0, "
              "HypercubeNav-d50-v0, HypercubeNav-d500-v0, HypercubeNav-d50-Noise0.01-v0, "
              "HypercubeNav-d50-Noise1-v0, HypercubeNav-d5-Nuisance-v0" +
                  std::string(BATCHIRL_WITH_BOX2D ? ", LunarLander-v3" : "") +
                  std::string(BATCHIRL_WITH_MUJOCO ? ", Reacher-v5)" : ")"));
  }
  EXPECT_THROW(env_spec("cartpole-v1"), Error);
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

double parse(const std::string& s) {
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_TRUE(ec == std::errc() && p == s.data() + s.size()) << s;
  return v;
}

bool same_bits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

// resets.csv: reset(seed=N) and then a seedless reset(), 55 seeds up to 10^20, per env; the
// state bit for bit and the float32 observation (for Acrobot: numpy's float32 cos/sin).
TEST(EnvRegistryTest, ResetsMatchGymnasiumForEverySeed) {
  std::ifstream in(std::string(BATCHIRL_TEST_DATA) + "/gymnasium/resets.csv");
  ASSERT_TRUE(in);
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(
      line,
      "env,seed,second_reset,state_0,state_1,state_2,state_3,obs_0,obs_1,obs_2,obs_3,obs_4,obs_5");
  const std::map<std::string, std::string> ids = {
      {"CartPole", "CartPole-v1"}, {"MountainCar", "MountainCar-v0"}, {"Acrobot", "Acrobot-v1"}};
  std::map<std::string, std::unique_ptr<Env>> by_decimal, by_u64;
  int rows = 0, u64_seeds = 0;
  while (std::getline(in, line)) {
    const auto f = split_csv(line);
    ASSERT_EQ(f.size(), 13u) << line;
    const std::string& id = ids.at(f[0]);
    auto& env = by_decimal[f[0]];
    if (!env) env = make_env(id);
    auto& env64 = by_u64[f[0]];
    if (!env64) env64 = make_env(id);
    const bool second = f[2] == "1";
    uint64_t seed64 = 0;
    const bool fits =
        std::from_chars(f[1].data(), f[1].data() + f[1].size(), seed64).ec == std::errc();
    if (!second) {
      env->reset(SeedSequence::from_decimal(f[1]));
      if (fits) {
        env64->reset(seed64);
        ++u64_seeds;
      }
    } else {
      env->reset();
      if (fits) env64->reset();
    }
    const EnvSpec& spec = env->spec();
    for (int i = 0; i < spec.state_dim; ++i) {
      EXPECT_TRUE(same_bits(env->state()[i], parse(f[3 + i]))) << line << " state_" << i;
      if (fits) {
        EXPECT_TRUE(same_bits(env64->state()[i], parse(f[3 + i]))) << line;
      }
    }
    for (int i = 0; i < spec.obs_dim; ++i) {
      EXPECT_TRUE(same_bits(env->observation()[i], parse(f[7 + i]))) << line << " obs_" << i;
    }
    for (int i = spec.obs_dim; i < 6; ++i) EXPECT_EQ(f[7 + i], "") << line;
    EXPECT_EQ(env->elapsed_steps(), 0);
    ++rows;
  }
  EXPECT_EQ(rows, 330);
  EXPECT_EQ(u64_seeds, 3 * 54);  // all but 10^20
}

TEST(EnvRegistryTest, SeedlessFirstResetIsSeedZero) {
  auto a = make_env("CartPole-v1");
  auto b = make_env("CartPole-v1");
  a->reset();
  b->reset(0);
  EXPECT_TRUE(std::equal(a->state().begin(), a->state().end(), b->state().begin()));
}

}  // namespace
}  // namespace batchirl
