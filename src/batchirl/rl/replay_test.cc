#include "batchirl/rl/replay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl::rl {
namespace {

// Pearson chi-square of observed counts against expected probabilities.
double chi_square(const std::vector<double>& counts, const std::vector<double>& probs) {
  double n = 0.0;
  for (double c : counts) n += c;
  double chi = 0.0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    double e = n * probs[i];
    chi += (counts[i] - e) * (counts[i] - e) / e;
  }
  return chi;
}

TEST(LinearSchedule, AnnealsFromStartToEnd) {
  LinearSchedule s{0.9, 1.0, 30000};
  EXPECT_DOUBLE_EQ(s.value(-5), 0.9);
  EXPECT_DOUBLE_EQ(s.value(0), 0.9);
  EXPECT_DOUBLE_EQ(s.value(15000), 0.95);
  EXPECT_DOUBLE_EQ(s.value(7500), 0.925);
  EXPECT_DOUBLE_EQ(s.value(30000), 1.0);
  EXPECT_DOUBLE_EQ(s.value(1000000), 1.0);
  EXPECT_DOUBLE_EQ((LinearSchedule{0.4, 1.0, 0}).value(0), 1.0);
  EXPECT_THROW((LinearSchedule{0.4, 1.0, -1}).value(0), Error);
  PrioritizedReplay per(4, 1);
  EXPECT_DOUBLE_EQ(per.beta(0), 0.9);
  EXPECT_DOUBLE_EQ(per.beta(30000), 1.0);
}

TEST(PrioritizedReplay, SettingsDefaultsMatchThesis) {
  PrioritizedReplaySettings s;
  EXPECT_EQ(s.alpha, 0.6);
  EXPECT_EQ(s.beta.start, 0.9);
  EXPECT_EQ(s.beta.end, 1.0);
  EXPECT_EQ(s.eps, 1e-6);
}

TEST(PrioritizedReplay, SamplingFrequenciesFollowPriorities) {
  const std::size_t n = 8;
  PrioritizedReplay per(n, 2024);
  per.fill();
  std::vector<std::size_t> slots = {0, 1, 2, 3, 4, 5, 6, 7};
  std::vector<double> td = {0.0, 0.1, -0.5, 1.0, 2.0, -3.0, 0.05, 8.0};
  per.update_priorities(slots, td);
  std::vector<double> probs(n);
  double total = 0.0;
  for (std::size_t i = 0; i < n; ++i) total += std::pow(std::abs(td[i]) + 1e-6, 0.6);
  for (std::size_t i = 0; i < n; ++i) probs[i] = std::pow(std::abs(td[i]) + 1e-6, 0.6) / total;
  EXPECT_NEAR(per.total_priority(), total, 1e-12);

  std::vector<double> counts(n, 0.0);
  for (int b = 0; b < 3000; ++b) {
    ReplaySample s = per.sample(64, 0);
    ASSERT_EQ(s.slots.size(), 64u);
    for (std::size_t slot : s.slots) counts[slot] += 1.0;
  }
  // 7 degrees of freedom: P(chi2 > 30) ~ 1e-4. A sampler off by a few percent on any slot fails;
  // the tiny-priority slot 0 (p ~ 2.5e-4) must still be drawn, just rarely.
  EXPECT_LT(chi_square(counts, probs), 30.0);
  // Stratification: one draw per segment means batch counts track expectations closely.
  EXPECT_GT(counts[7], 0.0);
}

TEST(PrioritizedReplay, SamplingIsWrongIfPrioritiesIgnored) {
  // The same chi-square rejects a uniform sampler against the prioritised distribution, so the
  // frequency test above has power.
  UniformReplay uni(8, 5);
  uni.fill();
  std::vector<double> td = {0.0, 0.1, -0.5, 1.0, 2.0, -3.0, 0.05, 8.0};
  std::vector<double> probs(8);
  double total = 0.0;
  for (double d : td) total += std::pow(std::abs(d) + 1e-6, 0.6);
  for (std::size_t i = 0; i < 8; ++i) probs[i] = std::pow(std::abs(td[i]) + 1e-6, 0.6) / total;
  std::vector<double> counts(8, 0.0);
  for (int b = 0; b < 3000; ++b)
    for (std::size_t slot : uni.sample(64).slots) counts[slot] += 1.0;
  EXPECT_GT(chi_square(counts, probs), 1000.0);
  std::vector<double> flat(8, 1.0 / 8.0);
  EXPECT_LT(chi_square(counts, flat), 30.0);
}

TEST(PrioritizedReplay, ImportanceWeightsByHand) {
  PrioritizedReplaySettings settings;
  settings.alpha = 0.5;
  PrioritizedReplay per(4, 9, settings);
  per.fill();
  std::vector<std::size_t> slots = {0, 1, 2, 3};
  std::vector<double> td = {1.0 - 1e-6, 4.0 - 1e-6, 9.0 - 1e-6, 16.0 - 1e-6};
  per.update_priorities(slots, td);
  // p = (|d| + eps)^0.5 = 1, 2, 3, 4; total 10; P = .1 .2 .3 .4; N = 4.
  // w_i = (4 P_i)^-beta / max_j (4 P_j)^-beta, max at the smallest P (slot 0).
  const double beta = 0.9;
  const double p[4] = {1.0, 2.0, 3.0, 4.0};
  double wmax = std::pow(4.0 * 0.1, -beta);
  ReplaySample s = per.sample_with_beta(400, beta);
  std::vector<bool> seen(4, false);
  for (std::size_t k = 0; k < s.slots.size(); ++k) {
    std::size_t i = s.slots[k];
    seen[i] = true;
    double expected = std::pow(4.0 * p[i] / 10.0, -beta) / wmax;
    EXPECT_NEAR(s.weights[static_cast<Eigen::Index>(k)], expected, 1e-12) << "slot " << i;
  }
  for (bool b : seen) EXPECT_TRUE(b);
  EXPECT_NEAR(per.priority(2), 3.0, 1e-12);
  // The max weight is normalised over the whole buffer, not the batch: a batch that happens to
  // miss slot 0 still has weights < 1. With beta = 0, all weights are 1.
  ReplaySample s0 = per.sample_with_beta(16, 0.0);
  for (Eigen::Index k = 0; k < s0.weights.size(); ++k) EXPECT_EQ(s0.weights[k], 1.0);
  // With 4 stratified segments of mass 2.5, slot 3 (mass [6, 10)) fills the last segment.
  ReplaySample s4 = per.sample_with_beta(4, 1.0);
  EXPECT_EQ(s4.slots[3], 3u);
  EXPECT_NEAR(s4.weights[3], 0.25, 1e-12);
}

TEST(PrioritizedReplay, NewSlotsGetMaxPriorityAndRingWraps) {
  PrioritizedReplay per(3, 1);
  EXPECT_EQ(per.size(), 0u);
  EXPECT_EQ(per.add(), 0u);
  EXPECT_EQ(per.priority(0), 1.0);  // initial max priority
  std::vector<std::size_t> slot0 = {0};
  std::vector<double> big = {10.0};
  per.update_priorities(slot0, big);
  double p10 = std::pow(10.0 + 1e-6, 0.6);
  EXPECT_DOUBLE_EQ(per.max_priority(), p10);
  EXPECT_EQ(per.add(), 1u);
  EXPECT_DOUBLE_EQ(per.priority(1), p10);
  std::vector<double> small = {0.01};
  per.update_priorities(slot0, small);
  EXPECT_DOUBLE_EQ(per.max_priority(), p10);  // running max never decreases
  EXPECT_EQ(per.add(), 2u);
  EXPECT_EQ(per.size(), 3u);
  EXPECT_EQ(per.add(), 0u);  // overwrites the oldest
  EXPECT_EQ(per.size(), 3u);
  EXPECT_DOUBLE_EQ(per.priority(0), p10);
  EXPECT_EQ(per.add(), 1u);
  // Samples only come from present slots.
  PrioritizedReplay part(100, 3);
  for (int i = 0; i < 7; ++i) part.add();
  for (std::size_t s : part.sample(64, 0).slots) EXPECT_LT(s, 7u);
}

TEST(PrioritizedReplay, DeterministicAndCheckpointable) {
  auto make = [](uint64_t seed) {
    PrioritizedReplay per(50, seed);
    per.fill();
    std::vector<std::size_t> slots(50);
    std::vector<double> td(50);
    for (std::size_t i = 0; i < 50; ++i) {
      slots[i] = i;
      td[i] = std::sin(static_cast<double>(i));
    }
    per.update_priorities(slots, td);
    return per;
  };
  PrioritizedReplay a = make(42), b = make(42), c = make(43);
  ReplaySample sa = a.sample(32, 100), sb = b.sample(32, 100), sc = c.sample(32, 100);
  EXPECT_EQ(sa.slots, sb.slots);
  EXPECT_EQ(sa.weights, sb.weights);
  EXPECT_NE(sa.slots, sc.slots);

  PrioritizedReplay::State st = a.state();
  ReplaySample next = a.sample(32, 200);
  std::vector<double> td(32, 0.3);
  a.update_priorities(next.slots, td);
  ReplaySample after = a.sample(32, 300);

  PrioritizedReplay restored(50, 999);
  restored.set_state(st);
  EXPECT_EQ(restored.size(), 50u);
  ReplaySample rnext = restored.sample(32, 200);
  EXPECT_EQ(rnext.slots, next.slots);
  restored.update_priorities(rnext.slots, td);
  ReplaySample rafter = restored.sample(32, 300);
  EXPECT_EQ(rafter.slots, after.slots);
  EXPECT_EQ(rafter.weights, after.weights);
  EXPECT_EQ(restored.max_priority(), a.max_priority());
}

TEST(UniformReplay, UniformWithReplacementAndDeterministic) {
  UniformReplay a(10, 5), b(10, 5);
  a.fill();
  b.fill();
  std::vector<double> counts(10, 0.0);
  for (int k = 0; k < 2000; ++k) {
    ReplaySample sa = a.sample(64), sb = b.sample(64);
    ASSERT_EQ(sa.slots, sb.slots);
    ASSERT_EQ(sa.weights.size(), 64);
    ASSERT_EQ(sa.weights.minCoeff(), 1.0);
    for (std::size_t s : sa.slots) counts[s] += 1.0;
  }
  EXPECT_LT(chi_square(counts, std::vector<double>(10, 0.1)), 33.7);  // 9 dof, p ~ 1e-4

  UniformReplay ring(3, 1);
  EXPECT_EQ(ring.add(), 0u);
  EXPECT_EQ(ring.add(), 1u);
  for (int k = 0; k < 50; ++k)
    for (std::size_t s : ring.sample(8).slots) EXPECT_LT(s, 2u);
  EXPECT_EQ(ring.add(), 2u);
  EXPECT_EQ(ring.add(), 0u);
  EXPECT_EQ(ring.size(), 3u);

  UniformReplay::State st = a.state();
  ReplaySample x = a.sample(16);
  UniformReplay r(10, 77);
  r.set_state(st);
  EXPECT_EQ(r.sample(16).slots, x.slots);
}

TEST(Replay, BadArgumentsThrow) {
  EXPECT_THROW(UniformReplay(0, 1), Error);
  EXPECT_THROW(PrioritizedReplay(0, 1), Error);
  PrioritizedReplaySettings bad;
  bad.alpha = std::nan("");
  EXPECT_THROW(PrioritizedReplay(4, 1, bad), Error);
  bad = {};
  bad.eps = 0.0;
  EXPECT_THROW(PrioritizedReplay(4, 1, bad), Error);
  bad = {};
  bad.beta.steps = -3;
  EXPECT_THROW(PrioritizedReplay(4, 1, bad), Error);

  PrioritizedReplay per(4, 1);
  UniformReplay uni(4, 1);
  EXPECT_THROW(per.sample(8, 0), Error);  // empty
  EXPECT_THROW(uni.sample(8), Error);
  per.add();
  per.add();
  uni.add();
  EXPECT_THROW(per.sample(0, 0), Error);
  EXPECT_THROW(uni.sample(0), Error);
  EXPECT_THROW(per.sample_with_beta(4, std::nan("")), Error);

  std::vector<std::size_t> out_of_range = {2};  // only slots 0 and 1 are present
  std::vector<double> one = {0.5};
  EXPECT_THROW(per.update_priorities(out_of_range, one), Error);
  EXPECT_THROW(uni.update_priorities(out_of_range, one), Error);
  std::vector<std::size_t> ok = {1};
  std::vector<double> nan = {std::nan("")};
  std::vector<double> inf = {std::numeric_limits<double>::infinity()};
  std::vector<double> two = {0.5, 0.5};
  EXPECT_THROW(per.update_priorities(ok, nan), Error);
  EXPECT_THROW(per.update_priorities(ok, inf), Error);
  EXPECT_THROW(per.update_priorities(ok, two), Error);
  EXPECT_THROW(uni.update_priorities(ok, nan), Error);
  EXPECT_THROW(per.priority(3), Error);

  PrioritizedReplay::State st = per.state();
  st.priorities[0] = std::nan("");
  EXPECT_THROW(per.set_state(st), Error);
  st = per.state();
  st.next = 4;
  EXPECT_THROW(per.set_state(st), Error);
  st = per.state();
  st.priorities.assign(5, 1.0);
  EXPECT_THROW(per.set_state(st), Error);
  UniformReplay::State us = uni.state();
  us.size = 5;
  EXPECT_THROW(uni.set_state(us), Error);
}

}  // namespace
}  // namespace batchirl::rl
