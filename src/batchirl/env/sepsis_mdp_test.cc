#include "batchirl/env/sepsis_mdp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "batchirl/core/error.h"

namespace batchirl::sepsis {
namespace {

// One MDP and its optimal policy for the whole suite (enumeration and solve take a fraction of a
// second, but several tests need them).
const SepsisMdp& mdp() {
  static const SepsisMdp m;
  return m;
}
const PolicyIterationResult& optimum() {
  static const PolicyIterationResult r = policy_iteration(mdp());
  return r;
}

std::array<double, 8> levels(const Patient& p) {
  return {double(p.hr),  double(p.sbp),  double(p.o2),   double(p.glucose),
          double(p.abx), double(p.vaso), double(p.vent), double(p.diabetic)};
}

TEST(SepsisMdpTest, RowsAreDistributions) {
  for (int s = 0; s < kNumMdpStates; ++s) {
    for (int a = 0; a < kNumActions; ++a) {
      double total = 0.0;
      for (const Outcome& o : mdp().outcomes(s, a)) {
        ASSERT_GT(o.prob, 0.0);
        ASSERT_GE(o.next, 0);
        ASSERT_LT(o.next, kNumMdpStates);
        // Redirected: no occupied full state has terminal vitals.
        if (o.next < kNumFullStates) {
          ASSERT_FALSE(is_terminal(patient_from_full_index(o.next)));
        }
        total += o.prob;
      }
      ASSERT_NEAR(total, 1.0, 1e-12) << s << " " << a;
    }
  }
  EXPECT_EQ(mdp().transition(kDeath, 3, kDeath), 1.0);
  EXPECT_EQ(mdp().expected_reward(kDischarge, 0), 0.0);
}

// Non-diabetic, heart rate high, everything else normal, untreated, action 0: all four vitals
// fluctuate. Discharge = hr down (.1) · sbp stays (.8) · o2 stays (.9) · glucose stays (.8);
// death = at least 3 of {hr abnormal .9, sbp .2, o2 .1, glucose .2}.
TEST(SepsisMdpTest, HandComputedUntreatedStep) {
  const Patient p{2, 1, 1, 2, 0, 0, 0, 0};
  const int s = full_index(p);
  const double discharge = 0.1 * 0.8 * 0.9 * 0.8;
  const double death = 0.9 * 0.2 * 0.1 * 0.2 + 0.1 * 0.2 * 0.1 * 0.2 + 0.9 * 0.8 * 0.1 * 0.2 +
                       0.9 * 0.2 * 0.9 * 0.2 + 0.9 * 0.2 * 0.1 * 0.8;
  EXPECT_NEAR(mdp().transition(s, 0, kDischarge), discharge, 1e-15);  // 0.0576
  EXPECT_NEAR(mdp().transition(s, 0, kDeath), death, 1e-15);          // 0.0652
  EXPECT_NEAR(mdp().expected_reward(s, 0), discharge - death, 1e-15);
  // hr stays high (.9), sbp up (.1), o2 and glucose stay: 2 abnormal, alive.
  Patient next = p;
  next.sbp = 2;
  EXPECT_NEAR(mdp().transition(s, 0, full_index(next)), 0.9 * 0.1 * 0.9 * 0.8, 1e-15);
}

// Diabetic with low sbp given vasopressors only: sbp → normal .5, → high .4, stays .1, no sbp
// fluctuation; glucose +1 w.p. .5 and no glucose fluctuation; hr and o2 fluctuate.
TEST(SepsisMdpTest, HandComputedDiabeticVasopressors) {
  const Patient p{1, 0, 1, 2, 0, 0, 0, 1};
  const auto dist = next_patient_distribution(p, 1);
  std::map<int, double> by_index(dist.begin(), dist.end());
  Patient next = p;
  next.vaso = 1;
  next.sbp = 2;
  next.glucose = 3;
  EXPECT_NEAR(by_index[full_index(next)], 0.8 * 0.4 * 0.9 * 0.5, 1e-15);
  next.sbp = 1;
  next.glucose = 2;
  EXPECT_NEAR(by_index[full_index(next)], 0.8 * 0.5 * 0.9 * 0.5, 1e-15);
  // Glucose never falls under vasopressors and never rises by 2.
  for (const auto& [i, prob] : dist) {
    const int g = patient_from_full_index(i).glucose;
    EXPECT_TRUE(g == 2 || g == 3) << i;
    EXPECT_EQ(patient_from_full_index(i).diabetic, 1);
  }
  // Stopping antibiotics with normal hr and sbp: each goes high w.p. .1, neither fluctuates.
  const Patient on_abx{1, 1, 1, 2, 1, 0, 0, 0};
  Patient both_high = on_abx;
  both_high.abx = 0;
  both_high.hr = both_high.sbp = 2;
  const auto stop = next_patient_distribution(on_abx, 0);
  double p_both_high = 0.0;
  for (const auto& [i, prob] : stop) {
    const Patient q = patient_from_full_index(i);
    if (q.hr == 2 && q.sbp == 2) p_both_high += prob;
    EXPECT_NE(q.hr, 0);  // no fluctuation down
  }
  EXPECT_NEAR(p_both_high, 0.01, 1e-15);
}

// The enumeration against the simulator's own draws: 20 000 steps from each of 32 (state,
// action) pairs; every frequency within 5 standard errors of its probability, and no outcome
// outside the enumerated support.
TEST(SepsisMdpTest, EnumerationMatchesMonteCarlo) {
  auto env = make_env("Sepsis-Sim-v2");
  env->reset(2024);
  const Patient starts[] = {{0, 0, 0, 1, 0, 0, 0, 0},
                            {2, 1, 0, 3, 1, 1, 1, 1},
                            {2, 0, 1, 4, 1, 1, 0, 1},
                            {1, 2, 1, 0, 0, 1, 1, 0}};
  const int n = 20000;
  double worst_z = 0.0;
  for (const Patient& p : starts) {
    for (int a = 0; a < kNumActions; ++a) {
      std::map<int, int> counts;
      for (int i = 0; i < n; ++i) {
        env->set_state(levels(p));
        env->step(a);
        const auto s = env->state();
        const Patient q{int(s[0]), int(s[1]), int(s[2]), int(s[3]),
                        int(s[4]), int(s[5]), int(s[6]), int(s[7])};
        ++counts[full_index(q)];
      }
      const auto dist = next_patient_distribution(p, a);
      std::map<int, double> exact(dist.begin(), dist.end());
      for (const auto& [i, c] : counts) {
        ASSERT_TRUE(exact.count(i)) << "MC outcome " << i << " not enumerated, a = " << a;
      }
      for (const auto& [i, prob] : exact) {
        const double freq = static_cast<double>(counts[i]) / n;
        const double se = std::sqrt(prob * (1 - prob) / n);
        const double z = std::abs(freq - prob) / std::max(se, 1e-9);
        worst_z = std::max(worst_z, z);
        EXPECT_LT(z, 5.0) << "state " << full_index(p) << " action " << a << " next " << i
                          << ": exact " << prob << ", MC " << freq;
      }
    }
  }
  RecordProperty("worst_z", std::to_string(worst_z));
}

TEST(SepsisMdpTest, InitialDistributionMatchesResets) {
  const auto& d0 = mdp().initial();
  double total = 0.0, diabetic = 0.0;
  for (int s = 0; s < kNumMdpStates; ++s) {
    total += d0[s];
    if (d0[s] == 0.0) continue;
    ASSERT_LT(s, kNumFullStates);
    const Patient p = patient_from_full_index(s);
    EXPECT_FALSE(is_terminal(p));
    EXPECT_EQ(p.abx + p.vaso + p.vent, 0);
    diabetic += p.diabetic * d0[s];
  }
  EXPECT_NEAR(total, 1.0, 1e-12);
  // Rejection shifts the mix: not exactly the prior's 20%.
  EXPECT_GT(std::abs(diabetic - kPDiabetes), 1e-3);
  auto env = make_env("Sepsis-Sim-v2");
  const int n = 100000;
  std::vector<int> counts(kNumFullStates, 0);
  int diabetic_count = 0;
  for (int k = 0; k < n; ++k) {
    env->reset(static_cast<uint64_t>(k));
    const auto s = env->state();
    const Patient p{int(s[0]), int(s[1]), int(s[2]), int(s[3]), 0, 0, 0, int(s[7])};
    ++counts[full_index(p)];
    diabetic_count += p.diabetic;
  }
  EXPECT_NEAR(static_cast<double>(diabetic_count) / n, diabetic,
              5 * std::sqrt(diabetic * (1 - diabetic) / n));
  for (int s = 0; s < kNumFullStates; ++s) {
    const double se = std::sqrt(d0[s] * (1 - d0[s]) / n);
    EXPECT_LE(std::abs(static_cast<double>(counts[s]) / n - d0[s]), 5 * se + 1e-12) << s;
  }
}

TEST(SepsisMdpTest, PolicyIterationIsOptimal) {
  const PolicyIterationResult& opt = optimum();
  ASSERT_EQ(opt.policy.size(), static_cast<std::size_t>(kNumFullStates));
  EXPECT_GT(opt.iterations, 0);
  const double gamma = 0.99;
  // No single-state deviation improves (Bellman optimality on the exact values).
  for (int s = 0; s < kNumFullStates; ++s) {
    for (int a = 0; a < kNumActions; ++a) {
      double q = mdp().expected_reward(s, a);
      for (const Outcome& o : mdp().outcomes(s, a)) q += gamma * o.prob * opt.value[o.next];
      EXPECT_LE(q, opt.value[s] + 1e-9) << s << " " << a;
    }
  }
  // Deviating policies, evaluated exactly, are no better at any state.
  Pcg64 rng(3);
  for (int k = 0; k < 10; ++k) {
    std::vector<int> deviant = opt.policy;
    const int s = static_cast<int>(rng.below(kNumFullStates));
    deviant[s] = (deviant[s] + 1 + static_cast<int>(rng.below(7))) % kNumActions;
    const auto v = evaluate_discounted(mdp(), deterministic_policy(deviant), gamma);
    for (int t = 0; t < kNumMdpStates; ++t) ASSERT_LE(v[t], opt.value[t] + 1e-9);
  }
  // The exact solve agrees with iterative evaluation.
  const auto iterative =
      evaluate_discounted_iterative(mdp(), deterministic_policy(opt.policy), gamma, 1e-13);
  for (int t = 0; t < kNumMdpStates; ++t) EXPECT_NEAR(iterative[t], opt.value[t], 1e-9);
}

TEST(SepsisMdpTest, FiniteHorizonConvergesToDiscountedAndBoundsHold) {
  const PolicyTable pi = epsilon_soft_policy(optimum().policy, 0.05);
  const auto discounted = evaluate_discounted(mdp(), pi, 0.9);
  const auto long_horizon = finite_horizon_values(mdp(), pi, 0.9, 400);
  for (int s = 0; s < kNumMdpStates; ++s) EXPECT_NEAR(long_horizon[s], discounted[s], 1e-12);
  // One step: the expected reward.
  const auto one = finite_horizon_values(mdp(), deterministic_policy(optimum().policy), 1.0, 1);
  for (int s = 0; s < kNumFullStates; ++s) {
    EXPECT_DOUBLE_EQ(one[s], mdp().expected_reward(s, optimum().policy[s]));
  }
  // Values of rewards in {−1, 0, +1}, paid at most once, lie in [−1, 1].
  for (double v : finite_horizon_values(mdp(), uniform_policy(), 1.0, 20)) {
    EXPECT_GE(v, -1.0);
    EXPECT_LE(v, 1.0);
  }
}

TEST(SepsisMdpTest, EpsilonSoftAndLiftedPolicies) {
  const PolicyTable pi = epsilon_soft_policy(optimum().policy, 0.05);
  for (int s = 0; s < kNumFullStates; ++s) {
    EXPECT_DOUBLE_EQ(pi(s, optimum().policy[s]), 0.95);
    EXPECT_NEAR(pi.row(s).sum(), 1.0, 1e-12);
    for (int a = 0; a < kNumActions; ++a) {
      if (a != optimum().policy[s]) {
        EXPECT_DOUBLE_EQ(pi(s, a), 0.05 / 7);
      }
    }
  }
  RowMatrixD obs = RowMatrixD::Zero(kNumObsStates, kNumActions);
  obs.col(5).setOnes();
  const PolicyTable lifted = lift_observation_policy(obs);
  EXPECT_EQ(lifted(3, 5), 1.0);
  EXPECT_EQ(lifted(720 + 3, 5), 1.0);
  EXPECT_THROW(lift_observation_policy(RowMatrixD::Zero(10, 8)), Error);
  std::vector<int> bad(kNumFullStates, 0);
  bad[7] = 8;
  EXPECT_THROW(deterministic_policy(bad), Error);
}

// The exact episode values against the simulator's episodes (20 steps), for a policy over the
// full state (the optimal one, ε-soft) at γ = 1 and 0.99.
TEST(SepsisMdpTest, EpisodeValueMatchesRollouts) {
  const PolicyTable pi = epsilon_soft_policy(optimum().policy, 0.05);
  auto env = make_env("Sepsis-Sim-v2");
  Pcg64 act(99);
  const int n = 40000;
  double sum1 = 0, sum1_sq = 0, sum99 = 0;
  for (int k = 0; k < n; ++k) {
    env->reset(static_cast<uint64_t>(k) + 500000);
    double ret = 0, disc = 0, w = 1;
    while (true) {
      const auto s = env->state();
      const Patient p{int(s[0]), int(s[1]), int(s[2]), int(s[3]),
                      int(s[4]), int(s[5]), int(s[6]), int(s[7])};
      const int fs = full_index(p);
      double u = act.uniform(), cdf = 0;
      int a = kNumActions - 1;
      for (int b = 0; b < kNumActions; ++b) {
        cdf += pi(fs, b);
        if (u < cdf) {
          a = b;
          break;
        }
      }
      const StepResult r = env->step(a);
      ret += r.reward;
      disc += w * r.reward;
      w *= 0.99;
      if (r.terminated || r.truncated) break;
    }
    sum1 += ret;
    sum1_sq += ret * ret;
    sum99 += disc;
  }
  const double mean1 = sum1 / n;
  const double se = std::sqrt((sum1_sq / n - mean1 * mean1) / n);
  const double exact1 = episode_value(mdp(), pi, 1.0);
  const double exact99 = episode_value(mdp(), pi, 0.99);
  EXPECT_NEAR(mean1, exact1, 5 * se);
  EXPECT_NEAR(sum99 / n, exact99, 5 * se);
  RecordProperty("exact_gamma_1", std::to_string(exact1));
  RecordProperty("mc_gamma_1", std::to_string(mean1));
}

TEST(SepsisMdpTest, ValueIterationOnAnArbitraryReward) {
  Pcg64 rng(5);
  RowMatrixD r(kNumObsStates, kNumActions);
  for (int i = 0; i < r.rows(); ++i) {
    for (int a = 0; a < kNumActions; ++a) r(i, a) = rng.uniform(-1, 1);
  }
  // γ = 0: the greedy action of the reward itself.
  ValueIterationSettings myopic;
  myopic.gamma = 0.0;
  const ValueIterationResult m = value_iteration(mdp(), r, myopic);
  for (int s = 0; s < kNumFullStates; ++s) {
    int best = 0;
    for (int a = 1; a < kNumActions; ++a) {
      if (r(s % kNumObsStates, a) > r(s % kNumObsStates, best)) best = a;
    }
    EXPECT_EQ(m.policy[s], best);
    EXPECT_DOUBLE_EQ(m.value[s], r(s % kNumObsStates, best));
  }
  // γ = 0.95: the values satisfy the Bellman optimality equation and the policy is greedy.
  ValueIterationSettings vs;
  vs.gamma = 0.95;
  const ValueIterationResult v = value_iteration(mdp(), r, vs);
  for (int s = 0; s < kNumFullStates; ++s) {
    double best = -1e300, chosen = 0;
    for (int a = 0; a < kNumActions; ++a) {
      double q = r(s % kNumObsStates, a);
      for (const Outcome& o : mdp().outcomes(s, a)) q += vs.gamma * o.prob * v.value[o.next];
      best = std::max(best, q);
      if (a == v.policy[s]) chosen = q;
    }
    EXPECT_NEAR(v.value[s], best, 1e-8);
    EXPECT_NEAR(chosen, best, 1e-12);
  }
  EXPECT_EQ(v.value[kDeath], 0.0);
  // Its true value can then be judged.
  const double truth = episode_value(mdp(), deterministic_policy(v.policy), 1.0);
  EXPECT_GE(truth, -1.0);
  EXPECT_LE(truth, 1.0);
  ValueIterationSettings bad;
  bad.gamma = 1.0;
  EXPECT_THROW(value_iteration(mdp(), r, bad), Error);
}

}  // namespace
}  // namespace batchirl::sepsis
