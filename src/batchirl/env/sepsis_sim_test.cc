#include "batchirl/env/sepsis_sim.h"

#include <gtest/gtest.h>

#include <string>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

using sepsis::Patient;

std::array<double, 8> levels(const Patient& p) {
  return {double(p.hr),  double(p.sbp),  double(p.o2),   double(p.glucose),
          double(p.abx), double(p.vaso), double(p.vent), double(p.diabetic)};
}

Patient from_state(std::span<const double> s) {
  return {int(s[0]), int(s[1]), int(s[2]), int(s[3]), int(s[4]), int(s[5]), int(s[6]), int(s[7])};
}

TEST(SepsisSimTest, Spec) {
  const EnvSpec s = env_spec("Sepsis-Sim-v2");
  EXPECT_EQ(s.obs_dim, 7);
  EXPECT_EQ(s.state_dim, 8);
  EXPECT_EQ(s.num_actions, 8);
  EXPECT_EQ(s.max_episode_steps, 20);
  EXPECT_EQ(s.obs_high, (std::vector<float>{2, 2, 1, 4, 1, 1, 1}));
}

TEST(SepsisSimTest, IndexingRoundTripsAndMatchesTheSimulator) {
  for (int s = 0; s < sepsis::kNumFullStates; ++s) {
    EXPECT_EQ(sepsis::full_index(sepsis::patient_from_full_index(s)), s);
  }
  // State.get_state_idx's significance order: hr, sbp, o2, glucose, abx, vaso, vent.
  Patient p{2, 0, 1, 3, 0, 1, 0, 1};
  EXPECT_EQ(sepsis::obs_index(p), 2 * 240 + 0 * 80 + 1 * 40 + 3 * 8 + 0 * 4 + 1 * 2 + 0);
  EXPECT_EQ(sepsis::full_index(p), 720 + sepsis::obs_index(p));
  // Action bits: 4·abx + 2·vent + vaso.
  EXPECT_EQ(sepsis::action_abx(4), 1);
  EXPECT_EQ(sepsis::action_vent(2), 1);
  EXPECT_EQ(sepsis::action_vaso(1), 1);
  EXPECT_EQ(sepsis::action_vaso(6), 0);
}

TEST(SepsisSimTest, RewardRule) {
  Patient healthy;  // all normal, no treatment
  EXPECT_EQ(sepsis::reward(healthy), 1.0);
  Patient treated = healthy;
  treated.vent = 1;
  EXPECT_EQ(sepsis::reward(treated), 0.0);  // discharge needs every treatment off
  Patient three{0, 2, 0, 2, 0, 0, 0, 0};
  EXPECT_EQ(sepsis::num_abnormal(three), 3);
  EXPECT_EQ(sepsis::reward(three), -1.0);
  Patient two{0, 2, 1, 2, 1, 0, 0, 0};
  EXPECT_EQ(sepsis::reward(two), 0.0);
}

TEST(SepsisSimTest, ResetStartsAliveUntreatedAndHidesDiabetes) {
  auto env = make_env("Sepsis-Sim-v2");
  int diabetic = 0;
  for (uint64_t seed = 0; seed < 2000; ++seed) {
    env->reset(seed);
    const auto s = env->state();
    const auto o = env->observation();
    ASSERT_EQ(o.size(), 7u);
    ASSERT_EQ(s.size(), 8u);
    for (int i = 0; i < 7; ++i) EXPECT_EQ(o[i], static_cast<float>(s[i]));
    EXPECT_EQ(s[4] + s[5] + s[6], 0.0);  // treatments off
    const Patient p = from_state(s);
    EXPECT_FALSE(sepsis::is_terminal(p)) << seed;
    diabetic += static_cast<int>(s[7]);
  }
  // About 20% diabetic (the whole state is redrawn while terminal, so not exactly).
  EXPECT_GT(diabetic, 300);
  EXPECT_LT(diabetic, 560);
  // reset(seed) is reproducible.
  env->reset(7);
  const std::vector<double> a(env->state().begin(), env->state().end());
  env->step(3);
  env->reset(7);
  EXPECT_EQ(std::vector<double>(env->state().begin(), env->state().end()), a);
}

// Every step: flags = the action, reward = the rule on the reached state, terminated iff nonzero;
// both outcomes happen under random actions; 20 steps truncate.
TEST(SepsisSimTest, StepsFollowTheRules) {
  auto env = make_env("Sepsis-Sim-v2");
  Pcg64 pick(1);
  int deaths = 0, discharges = 0, truncations = 0;
  for (uint64_t k = 0; k < 3000; ++k) {
    env->reset(100 + k);
    for (int t = 0; t < 30; ++t) {
      const int a = static_cast<int>(pick.below(8));
      const StepResult r = env->step(a);
      const auto s = env->state();
      ASSERT_EQ(s[4], sepsis::action_abx(a));
      ASSERT_EQ(s[6], sepsis::action_vent(a));
      ASSERT_EQ(s[5], sepsis::action_vaso(a));
      const Patient p = from_state(s);
      ASSERT_EQ(r.reward, sepsis::reward(p));
      ASSERT_EQ(r.terminated, r.reward != 0.0);
      ASSERT_EQ(r.truncated, t + 1 >= 20);
      if (r.terminated) {
        (r.reward > 0 ? discharges : deaths)++;
        break;
      }
      if (r.truncated) {
        ++truncations;
        break;
      }
    }
  }
  EXPECT_GT(deaths, 100);
  EXPECT_GT(discharges, 100);
  EXPECT_GT(truncations, 10);
}

TEST(SepsisSimTest, TimeLimitTruncatesWithoutTerminating) {
  auto env = make_env("Sepsis-Sim-v2");
  // Normal vitals on antibiotics and ventilation, kept on: hr, sbp and o2 cannot move and the
  // treatment rules out discharge, so the step is neither death nor discharge.
  const Patient p{1, 1, 1, 2, 1, 0, 1, 0};
  const auto state = levels(p);
  env->set_state(state, 19);
  const StepResult r = env->step(6);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_EQ(env->state()[0], 1.0);
  EXPECT_EQ(env->state()[2], 1.0);
}

TEST(SepsisSimTest, SetStateRejectsNonLevels) {
  auto env = make_env("Sepsis-Sim-v2");
  std::array<double, 8> s = levels(Patient{});
  s[3] = 5;
  try {
    env->set_state(s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "Sepsis-Sim-v2: set_state: glucose = 5 is not a level in 0..4");
  }
  s[3] = 2;
  s[7] = 0.5;
  EXPECT_THROW(env->set_state(s), Error);
  EXPECT_THROW(env->set_state(std::span<const double>(s.data(), 7)), Error);
}

}  // namespace
}  // namespace batchirl
