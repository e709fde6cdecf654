// Off-policy evaluation against values known exactly: a two-step chain whose V^π is closed form,
// a self-loop that separates FQE's infinite horizon from WIS's recorded one, and the sepsis
// simulator's exact MDP.
#include "batchirl/eval/ope.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/env/env.h"
#include "batchirl/env/sepsis_mdp.h"
#include "batchirl/eval/collect.h"
#include "batchirl/eval/sepsis.h"

namespace batchirl {
namespace {

// π(·|s) from a table whose row is the observation's first value (an integer state id), or for
// Sepsis-Sim-v2 observations (7 levels) the simulator's observation index.
class TablePolicy : public Policy {
 public:
  TablePolicy(RowMatrixD table, int obs_dim, bool sepsis = false)
      : table_(std::move(table)), obs_dim_(obs_dim), sepsis_(sepsis) {}
  int num_actions() const override { return static_cast<int>(table_.cols()); }
  int obs_dim() const override { return obs_dim_; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.resize(obs.rows(), table_.cols());
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      int row = static_cast<int>(obs(i, 0));
      if (sepsis_) {
        const sepsis::Patient p{static_cast<int>(obs(i, 0)), static_cast<int>(obs(i, 1)),
                                static_cast<int>(obs(i, 2)), static_cast<int>(obs(i, 3)),
                                static_cast<int>(obs(i, 4)), static_cast<int>(obs(i, 5)),
                                static_cast<int>(obs(i, 6)), 0};
        row = sepsis::obs_index(p);
      }
      probs.row(i) = table_.row(row).cast<float>();
    }
  }
  std::string name() const override { return "table"; }

 private:
  RowMatrixD table_;
  int obs_dim_;
  bool sepsis_;
};

// The chain: s = 0 → (a0, reward r0[a0]) → s = 1 → (a1, reward r1[a1]) → terminated.
constexpr double kR0[2] = {1.0, 0.0};
constexpr double kR1[2] = {0.0, 2.0};

void append_chain(Dataset& d, int a0, int a1) {
  Episode e;
  e.observations.resize(2, 1);
  e.observations << 0.0f, 1.0f;
  e.next_observations.resize(2, 1);
  e.next_observations << 1.0f, 2.0f;
  e.actions = {a0, a1};
  e.rewards = {kR0[a0], kR1[a1]};
  e.terminated = true;
  d.append_episode(e);
}

Dataset chain_dataset() {
  Dataset d;
  d.num_actions = 2;
  d.observations.resize(0, 1);
  d.next_observations.resize(0, 1);
  return d;
}

// Every (a0, a1) pair `copies` times: uniform behaviour, exactly balanced.
Dataset balanced_chain(int copies) {
  Dataset d = chain_dataset();
  for (int c = 0; c < copies; ++c)
    for (int a0 = 0; a0 < 2; ++a0)
      for (int a1 = 0; a1 < 2; ++a1) append_chain(d, a0, a1);
  return d;
}

// Actions drawn from b(1|s) = b1[s].
Dataset sampled_chain(int episodes, const double b1[2], uint64_t seed) {
  Dataset d = chain_dataset();
  Pcg64 rng(seed);
  for (int k = 0; k < episodes; ++k) {
    const int a0 = rng.uniform() < b1[0] ? 1 : 0;
    const int a1 = rng.uniform() < b1[1] ? 1 : 0;
    append_chain(d, a0, a1);
  }
  return d;
}

// Rows for states 0, 1, and 2 (the terminal s′, never bootstrapped from).
RowMatrixD chain_table(double p1_at_0, double p1_at_1) {
  RowMatrixD t(3, 2);
  t << 1 - p1_at_0, p1_at_0, 1 - p1_at_1, p1_at_1, 0.5, 0.5;
  return t;
}

double chain_value(double p1_at_0, double p1_at_1, double gamma) {
  const double v1 = (1 - p1_at_1) * kR1[0] + p1_at_1 * kR1[1];
  return (1 - p1_at_0) * kR0[0] + p1_at_0 * kR0[1] + gamma * v1;
}

FqeSettings fast_fqe(double gamma) {
  FqeSettings s;
  s.gamma = gamma;
  s.hidden = {32, 32};
  s.iterations = 3000;
  s.target_update_every = 100;
  s.batch_size = 64;
  return s;
}

TEST(OpeTest, FqeRecoversTheClosedFormValueOfAStochasticPolicy) {
  const Dataset d = balanced_chain(25);
  const TablePolicy pi(chain_table(0.2, 0.7), 1);
  const double truth = chain_value(0.2, 0.7, 0.9);  // 0.8 + 0.9 · 1.4 = 2.06
  const OpeResult r = fqe(d, pi, recorded_rewards(d), fast_fqe(0.9));
  EXPECT_NEAR(r.estimate, truth, 0.02) << "truth " << truth;
  EXPECT_EQ(r.method, "fqe");
  EXPECT_EQ(r.reward, "recorded");
  EXPECT_EQ(r.episodes, 100);
  EXPECT_EQ(r.transitions, 200);
  // Every episode starts in state 0, so the start-state bootstrap has nothing to vary.
  EXPECT_NEAR(r.ci_low, r.estimate, 1e-6);
  EXPECT_NEAR(r.ci_high, r.estimate, 1e-6);
  ASSERT_TRUE(r.bellman_rmse.has_value());
  EXPECT_LT(*r.bellman_rmse, 0.05);
  // A different policy gets a different value: FQE is not returning the data's average return.
  const TablePolicy other(chain_table(0.9, 0.1), 1);
  const OpeResult o = fqe(d, other, recorded_rewards(d), fast_fqe(0.9));
  EXPECT_NEAR(o.estimate, chain_value(0.9, 0.1, 0.9), 0.02);
}

TEST(OpeTest, WisIsExactOnBalancedDataAndEqualsTheMeanReturnWhenPiIsB) {
  const Dataset d = balanced_chain(10);
  const TablePolicy b(chain_table(0.5, 0.5), 1);
  // π = b: every weight is 1, so PDWIS is the empirical mean discounted return.
  const OpeResult same = wis(d, b, b, recorded_rewards(d), {.gamma = 0.9});
  double mean = 0.0;
  for (int e = 0; e < d.num_episodes(); ++e)
    mean += d.rewards[d.episode_begin(e)] + 0.9 * d.rewards[d.episode_begin(e) + 1];
  mean /= d.num_episodes();
  EXPECT_NEAR(same.estimate, mean, 1e-12);
  EXPECT_NEAR(*same.ess, d.num_episodes(), 1e-9);
  // π ≠ b on exactly balanced data: the per-step self-normalised weights give V^π exactly.
  const TablePolicy pi(chain_table(0.2, 0.7), 1);
  const OpeResult r = wis(d, pi, b, recorded_rewards(d), {.gamma = 0.9});
  // Exact up to the policies' float32 probabilities.
  EXPECT_NEAR(r.estimate, chain_value(0.2, 0.7, 0.9), 1e-6);
  EXPECT_LT(*r.ess, d.num_episodes());
  EXPECT_EQ(r.horizon, "recorded episodes");
  EXPECT_EQ(r.ci, "episode bootstrap");
}

TEST(OpeTest, WisWithAGreedyPolicyKeepsOnlyTheEpisodesItWouldHaveTaken) {
  const Dataset d = balanced_chain(10);
  const TablePolicy b(chain_table(0.5, 0.5), 1);
  const TablePolicy greedy(chain_table(0.0, 1.0), 1);  // a0 = 0, a1 = 1: 1 + 0.9 · 2
  const OpeResult r = wis(d, greedy, b, recorded_rewards(d), {.gamma = 0.9});
  EXPECT_NEAR(r.estimate, 2.8, 1e-9);
  // A quarter of the episodes follow it all the way: weight 4 each, the rest 0.
  EXPECT_EQ(*r.nonzero_weight_episodes, 10);
  EXPECT_NEAR(*r.ess, 10.0, 1e-9);
  EXPECT_EQ(*r.weighted_steps, 2);
  EXPECT_EQ(*r.longest_episode, 2);
  // Where every episode has left π by step 1, only step 0 is estimated (and it says so).
  Dataset left = chain_dataset();
  for (int k = 0; k < 3; ++k) append_chain(left, 0, 0);
  const OpeResult l = wis(left, greedy, b, recorded_rewards(left), {.gamma = 0.9});
  EXPECT_EQ(*l.weighted_steps, 1);
  EXPECT_NEAR(l.estimate, kR0[0], 1e-12);
}

TEST(OpeTest, WisIsCloseToTheTruthWithEnoughSampledData) {
  const double b1[2] = {0.6, 0.3};
  const Dataset d = sampled_chain(4000, b1, 11);
  const TablePolicy b(chain_table(b1[0], b1[1]), 1);
  const TablePolicy pi(chain_table(0.1, 0.8), 1);
  const double truth = chain_value(0.1, 0.8, 0.95);
  const OpeResult r = wis(d, pi, b, recorded_rewards(d), {.gamma = 0.95});
  EXPECT_NEAR(r.estimate, truth, 0.05);
  EXPECT_LE(r.ci_low, truth);
  EXPECT_GE(r.ci_high, truth);
  EXPECT_LT(r.ci_high - r.ci_low, 0.2);
  // The behaviour's own value is far from π's: the estimate is not just the data's average.
  EXPECT_GT(std::abs(chain_value(b1[0], b1[1], 0.95) - truth), 0.5);
}

// One state, one action, reward 1, episodes of 10 steps cut by a time limit: FQE bootstraps past
// the cut (1 / (1 − γ) = 10), WIS counts the recorded steps (Σ_{t<10} γ^t).
TEST(OpeTest, FqeBootstrapsTruncatedEpisodesAndWisStopsAtTheCut) {
  Dataset d;
  d.num_actions = 1;
  d.observations.resize(0, 1);
  d.next_observations.resize(0, 1);
  for (int k = 0; k < 20; ++k) {
    Episode e;
    e.observations = RowMatrixF::Zero(10, 1);
    e.next_observations = RowMatrixF::Zero(10, 1);
    e.actions.assign(10, 0);
    e.rewards.assign(10, 1.0);
    e.truncated = true;
    d.append_episode(e);
  }
  const TablePolicy pi(RowMatrixD::Ones(1, 1), 1);
  FqeSettings s = fast_fqe(0.9);
  s.iterations = 4000;
  s.target_update_every = 50;
  const OpeResult f = fqe(d, pi, recorded_rewards(d), s);
  EXPECT_NEAR(f.estimate, 10.0, 0.2);
  const OpeResult w = wis(d, pi, pi, recorded_rewards(d), {.gamma = 0.9});
  EXPECT_NEAR(w.estimate, (1 - std::pow(0.9, 10)) / (1 - 0.9), 1e-9);
}

TEST(OpeTest, LearnedRewardsReplaceTheRecordedOnes) {
  const Dataset d = balanced_chain(5);
  // r(s, a) = 3 if a = 1 else 0, whatever the recorded reward says.
  const OpeRewards learned =
      function_rewards(d, [](std::span<const float>, int a) { return a == 1 ? 3.0 : 0.0; });
  EXPECT_EQ(learned.kind, "learned");
  const TablePolicy b(chain_table(0.5, 0.5), 1);
  const TablePolicy pi(chain_table(0.2, 0.7), 1);
  const OpeResult r = wis(d, pi, b, learned, {.gamma = 0.9});
  EXPECT_NEAR(r.estimate, 0.2 * 3 + 0.9 * 0.7 * 3, 1e-6);
  EXPECT_EQ(r.reward, "learned");
  EXPECT_EQ(to_json(r)["reward"], "learned");
}

TEST(OpeTest, SameSeedGivesIdenticalNumbersAndTheSeedMatters) {
  const double b1[2] = {0.5, 0.5};
  const Dataset d = sampled_chain(200, b1, 3);
  const TablePolicy b(chain_table(0.5, 0.5), 1);
  const TablePolicy pi(chain_table(0.2, 0.7), 1);
  FqeSettings s = fast_fqe(0.9);
  s.iterations = 500;
  const OpeResult f1 = fqe(d, pi, recorded_rewards(d), s), f2 = fqe(d, pi, recorded_rewards(d), s);
  EXPECT_EQ(f1.estimate, f2.estimate);
  EXPECT_EQ(f1.ci_low, f2.ci_low);
  EXPECT_EQ(f1.ci_high, f2.ci_high);
  const OpeResult w1 = wis(d, pi, b, recorded_rewards(d), {.gamma = 0.9, .seed = 5});
  const OpeResult w2 = wis(d, pi, b, recorded_rewards(d), {.gamma = 0.9, .seed = 5});
  EXPECT_EQ(w1.estimate, w2.estimate);
  EXPECT_EQ(w1.ci_low, w2.ci_low);
  EXPECT_EQ(w1.ci_high, w2.ci_high);
  s.seed = 1;
  EXPECT_NE(fqe(d, pi, recorded_rewards(d), s).estimate, f1.estimate);
  const OpeResult w3 = wis(d, pi, b, recorded_rewards(d), {.gamma = 0.9, .seed = 6});
  EXPECT_EQ(w3.estimate, w1.estimate);  // the point estimate has no randomness
  EXPECT_TRUE(w3.ci_low != w1.ci_low || w3.ci_high != w1.ci_high);
  const nlohmann::json j = to_json(w1);
  for (const char* k : {"estimate", "ci_low", "ci_high", "method", "reward", "gamma", "episodes",
                        "ess", "seconds", "settings"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["settings"]["seed"], 5);
}

// eval acts greedily (the uniform random policy excepted); as_evaluated gives that policy.
TEST(OpeTest, AsEvaluatedIsGreedyExceptForTheRandomPolicy) {
  const auto soft = std::make_shared<TablePolicy>(chain_table(0.2, 0.7), 1);
  const auto greedy = as_evaluated(soft);
  RowMatrixF obs(3, 1), probs;
  obs << 0, 1, 2;
  greedy->probabilities(obs, probs);
  RowMatrixF expected(3, 2);
  expected << 1, 0, 0, 1, 1, 0;  // argmax, ties (state 2: ½, ½) to the lowest action
  EXPECT_EQ(probs, expected);
  const Dataset d = balanced_chain(10);
  const TablePolicy b(chain_table(0.5, 0.5), 1);
  // Greedy of (0.2, 0.7) is a0 = 0, a1 = 1: 1 + 0.9 · 2, not the soft policy's 2.06.
  EXPECT_NEAR(wis(d, *greedy, b, recorded_rewards(d), {.gamma = 0.9}).estimate, 2.8, 1e-9);
  const auto random = std::make_shared<RandomPolicy>(1, 2);
  EXPECT_EQ(as_evaluated(random), random);
  const auto mixture = std::make_shared<MixturePolicy>(
      std::vector<std::shared_ptr<const Policy>>{soft, random}, std::vector<double>{0.5, 0.5});
  EXPECT_THROW(as_evaluated(mixture), Error);
}

// A per-episode mixture's value is the λ-weighted sum of its components' values; the bootstrap
// replicates pair up (same seed, same data), so the interval is of the summed replicates.
TEST(OpeTest, MixtureCombinesItsComponentsValues) {
  const double b1[2] = {0.5, 0.5};
  const Dataset d = sampled_chain(400, b1, 9);
  const TablePolicy b(chain_table(0.5, 0.5), 1);
  const TablePolicy p1(chain_table(0.0, 1.0), 1), p2(chain_table(1.0, 0.0), 1);
  const WisSettings s{.gamma = 0.9, .seed = 4};
  const OpeResult r1 = wis(d, p1, b, recorded_rewards(d), s),
                  r2 = wis(d, p2, b, recorded_rewards(d), s);
  const OpeResult m = combine_mixture({r1, r2}, {0.25, 0.75});
  EXPECT_NEAR(m.estimate, 0.25 * r1.estimate + 0.75 * r2.estimate, 1e-12);
  EXPECT_NEAR(r1.estimate, 2.8, 1e-9);  // each greedy component is exact: only its own episodes
  EXPECT_NEAR(r2.estimate, 0.0, 1e-9);
  ASSERT_EQ(m.replicates.size(), 200u);
  EXPECT_NEAR(m.replicates[7], 0.25 * r1.replicates[7] + 0.75 * r2.replicates[7], 1e-12);
  EXPECT_LE(m.ci_low, m.estimate);
  EXPECT_GE(m.ci_high, m.estimate);
  const nlohmann::json j = to_json(m);
  ASSERT_EQ(j["components"].size(), 2u);
  EXPECT_EQ(j["components"][1]["weight"], 0.75);
  EXPECT_TRUE(j["ess"].is_null());
  EXPECT_THROW(combine_mixture({r1, fqe(d, p2, recorded_rewards(d), fast_fqe(0.9))}, {0.5, 0.5}),
               Error);
}

// Error text of f(), or "" if it does not throw.
template <typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OpeTest, BadInputsAreOneLineErrorsNamingTheField) {
  const Dataset d = balanced_chain(2);
  const TablePolicy pi(chain_table(0.2, 0.7), 1);
  const OpeRewards rr = recorded_rewards(d);
  auto contains = [](const std::string& text, const std::string& what) {
    EXPECT_NE(text.find(what), std::string::npos) << text;
    EXPECT_EQ(text.find('\n'), std::string::npos) << text;
  };
  // gamma outside [0, 1), NaN included.
  for (double g : {1.0, -0.1, std::nan("")}) {
    contains(error_of([&] { fqe(d, pi, rr, {.gamma = g}); }), "fqe: gamma: must be in [0, 1)");
    contains(error_of([&] { wis(d, pi, pi, rr, {.gamma = g}); }), "wis: gamma: must be in [0, 1)");
  }
  contains(error_of([&] { wis(d, pi, pi, rr, {.behaviour_floor = 0}); }), "behaviour_floor");
  contains(error_of([&] { fqe(d, pi, rr, {.iterations = 0}); }), "fqe: iterations");
  contains(error_of([&] { fqe(d, pi, rr, {.bootstrap = 0}); }), "fqe: bootstrap");
  // Continuous actions.
  Dataset box;
  box.action_kind = ActionKind::kContinuous;
  box.observations.resize(0, 1);
  box.next_observations.resize(0, 1);
  box.continuous_actions.resize(0, 1);
  Episode e;
  e.observations = RowMatrixF::Zero(1, 1);
  e.next_observations = RowMatrixF::Zero(1, 1);
  e.continuous_actions = RowMatrixF::Zero(1, 1);
  e.rewards = {1.0};
  box.append_episode(e);
  contains(error_of([&] { fqe(box, pi, recorded_rewards(box)); }), "continuous actions");
  contains(error_of([&] { wis(box, pi, pi, recorded_rewards(box)); }), "continuous actions");
  // Empty.
  const Dataset empty = chain_dataset();
  contains(error_of([&] { fqe(empty, pi, recorded_rewards(empty)); }), "fqe: the dataset is empty");
  contains(error_of([&] { wis(empty, pi, pi, recorded_rewards(empty)); }),
           "wis: the dataset is empty");
  // A policy of another observation width, or another action count.
  const TablePolicy wide(chain_table(0.2, 0.7), 3);
  contains(error_of([&] { fqe(d, wide, rr); }), "takes 3 observation values, the data has 1");
  contains(error_of([&] { wis(d, pi, wide, rr); }), "behaviour policy table takes 3");
  const TablePolicy three(RowMatrixD::Constant(3, 3, 1.0 / 3), 1);
  contains(error_of([&] { fqe(d, three, rr); }), "has 3 actions, the data has 2");
  // NaN rewards: recorded, learned, and a reward vector of the wrong length.
  Dataset nan_data = d;
  nan_data.rewards[3] = std::nan("");
  contains(error_of([&] { recorded_rewards(nan_data); }), "rewards: transition 3");
  const OpeRewards nan_learned =
      function_rewards(d, [](std::span<const float>, int) { return std::nan(""); });
  contains(error_of([&] { fqe(d, pi, nan_learned); }), "fqe: rewards: transition 0");
  contains(error_of([&] { wis(d, pi, pi, nan_learned); }), "wis: rewards: transition 0");
  contains(error_of([&] {
             fqe(d, pi, OpeRewards{"recorded", {1.0}});
           }),
           "fqe: rewards: 1 values for 16 transitions");
  // A policy whose probabilities are not a distribution.
  RowMatrixD broken = chain_table(0.2, 0.7);
  broken(0, 0) = std::nan("");
  contains(error_of([&] { fqe(d, TablePolicy(broken, 1), rr); }), "evaluated policy table");
  // Subsampled episodes: per-decision weights would skip the missing decisions.
  Dataset sub = d;  // episodes of 2 steps; the first one's second step recorded at t = 2
  sub.time_index = d.time_steps();
  sub.time_index[1] = 2;
  contains(error_of([&] { wis(sub, pi, pi, recorded_rewards(sub)); }),
           "wis: the dataset's time index skips steps");
  EXPECT_NO_THROW(wis(d, pi, pi, rr));
}

// π never takes the first action any episode took: nothing to weight, and the result says so
// instead of inventing a number.
// The support shares by hand: data logs (a0, a1) = (0, 0) three times and (1, 1) once.
TEST(OpeTest, ActionSupportSharesAndTheWarning) {
  Dataset d = chain_dataset();
  for (int k = 0; k < 3; ++k) append_chain(d, 0, 0);
  append_chain(d, 1, 1);
  // π always takes action 1: logged in 2 of 8 transitions.
  const TablePolicy always1(chain_table(1.0, 1.0), 1);
  ActionSupport s = action_support(d, always1, nullptr);
  EXPECT_DOUBLE_EQ(s.logged_action_share, 0.25);
  EXPECT_FALSE(s.behaviour_supported_share.has_value());
  EXPECT_DOUBLE_EQ(s.support_share(), 0.25);
  EXPECT_NE(s.warning.find("75%"), std::string::npos) << s.warning;
  // A behaviour model that gives action 1 probability 0.25 at s = 0 and 0.01 at s = 1: π's action
  // is supported (≥ 0.05) at s = 0 only, half the transitions.
  const TablePolicy b(chain_table(0.25, 0.01), 1);
  s = action_support(d, always1, &b);
  EXPECT_DOUBLE_EQ(*s.behaviour_supported_share, 0.5);
  EXPECT_DOUBLE_EQ(s.support_share(), 0.5);
  EXPECT_NE(s.warning.find("behaviour model"), std::string::npos) << s.warning;
  // A stochastic π's mass counts: 0.5 on action 0, supported everywhere by b.
  const TablePolicy half(chain_table(0.5, 0.5), 1);
  s = action_support(d, half, &b);
  EXPECT_DOUBLE_EQ(s.logged_action_share, 0.5);
  EXPECT_DOUBLE_EQ(*s.behaviour_supported_share, 0.5 + 0.5 * 0.5);
  // The logged policy itself: no warning.
  const TablePolicy always0(chain_table(0.0, 0.0), 1);
  s = action_support(d, always0, &b);
  EXPECT_DOUBLE_EQ(s.logged_action_share, 0.75);
  EXPECT_DOUBLE_EQ(*s.behaviour_supported_share, 1.0);
  EXPECT_TRUE(s.warning.empty()) << s.warning;  // the behaviour's share decides
  EXPECT_TRUE(to_json(s)["warning"].is_null());
  EXPECT_NE(error_of([&] { action_support(d, always0, &b, 1.5); }).find("threshold"),
            std::string::npos);
}

TEST(OpeTest, WisWithNothingToWeightHasNoEstimate) {
  Dataset only_a0 = chain_dataset();
  append_chain(only_a0, 0, 0);
  const TablePolicy b(chain_table(0.5, 0.5), 1);
  const OpeResult r =
      wis(only_a0, TablePolicy(chain_table(1.0, 0.5), 1), b, recorded_rewards(only_a0));
  EXPECT_TRUE(std::isnan(r.estimate));
  EXPECT_TRUE(std::isnan(r.ci_low) && std::isnan(r.ci_high));
  EXPECT_EQ(*r.weighted_steps, 0);
  EXPECT_EQ(*r.ess, 0.0);
  EXPECT_NE(r.note.find("nothing to weight"), std::string::npos) << r.note;
  const nlohmann::json j = to_json(r);
  EXPECT_TRUE(j["estimate"].is_null());
  EXPECT_TRUE(j["ci_low"].is_null());
  EXPECT_EQ(j["note"], r.note);
}

// Sepsis-Sim-v2, whose MDP is enumerated exactly: 1000 episodes of a soft behaviour policy over
// observations (40% uniform), and a sharper evaluation policy (20% uniform) around the same
// actions: V^π = 0.20 (20 steps) / 0.28 (infinite), V^b = −0.05 / −0.08. WIS is checked against the
// exact 20-step value (the episodes' own horizon), FQE against the exact infinite-horizon value (it
// bootstraps the time-limit cut), and both must be nearer to π's truth than b's own value is.
TEST(OpeTest, SepsisSimulatorEstimatesAreNearTheExactValues) {
  const sepsis::SepsisMdp mdp;
  const SepsisReferences refs = sepsis_references(mdp);
  // Soft around the optimum of the non-diabetic patient with that observation.
  auto soft = [&](double eps) {
    RowMatrixD t(sepsis::kNumObsStates, sepsis::kNumActions);
    for (int o = 0; o < sepsis::kNumObsStates; ++o) {
      t.row(o).setConstant(eps / sepsis::kNumActions);
      t(o, refs.optimum.policy[static_cast<std::size_t>(o)]) += 1 - eps;
    }
    return t;
  };
  const RowMatrixD b_table = soft(0.4), pi_table = soft(0.2);
  const TablePolicy b(b_table, sepsis::kObsDim, true), pi(pi_table, sepsis::kObsDim, true);
  auto env = make_env("Sepsis-Sim-v2");
  RolloutSettings rs;
  rs.episodes = 1000;
  rs.seed = 123;
  rs.stochastic = true;
  const Dataset d = collect_episodes(*env, b, rs);
  const double gamma = 0.99;
  const sepsis::PolicyTable pi_full = sepsis::lift_observation_policy(pi_table);
  const double truth20 = sepsis::episode_value(mdp, pi_full, gamma);
  const double truth_inf =
      sepsis::expected_start_value(mdp, sepsis::evaluate_discounted(mdp, pi_full, gamma));
  const double b20 = sepsis::episode_value(mdp, sepsis::lift_observation_policy(b_table), gamma);
  const double b_inf = sepsis::expected_start_value(
      mdp, sepsis::evaluate_discounted(mdp, sepsis::lift_observation_policy(b_table), gamma));

  const OpeResult w = wis(d, pi, b, recorded_rewards(d), {.gamma = gamma});
  FqeSettings fs;
  fs.gamma = gamma;
  fs.iterations = 10000;  // half the default: 100 FQE iterations
  const OpeResult f = fqe(d, pi, recorded_rewards(d), fs);
  std::cout << "sepsis: truth (20 steps) " << truth20 << ", truth (infinite) " << truth_inf
            << "; behaviour " << b20 << " / " << b_inf << "; WIS " << w.estimate << " [" << w.ci_low
            << ", " << w.ci_high << "] ess " << *w.ess << " (" << w.seconds << " s); FQE "
            << f.estimate << " [" << f.ci_low << ", " << f.ci_high << "] (" << f.seconds << " s)\n";
  // Measured on cohorts 1, 2, 3 and 123: WIS off by 0.000–0.031, its interval always covering
  // the truth; FQE off by 0.015–0.079 (its interval leaves Q's own error out, so no coverage is
  // asked of it).
  EXPECT_NEAR(w.estimate, truth20, 0.07);
  EXPECT_LE(w.ci_low, truth20);
  EXPECT_GE(w.ci_high, truth20);
  EXPECT_NEAR(f.estimate, truth_inf, 0.1);
  EXPECT_LT(std::abs(w.estimate - truth20), std::abs(b20 - truth20));
  EXPECT_LT(std::abs(f.estimate - truth_inf), std::abs(b_inf - truth_inf));
}

// The clinician's own cohort (its actions depend on the hidden diabetes flag, so its behaviour
// over observations is not known exactly: FQE only). The evaluated policy is the greedy optimum of
// the non-diabetic patient with each observation; its value must be estimated more closely than
// by the clinician's value (what "the data's own return" would say). Truth 0.712, clinician 0.594;
// measured on cohorts 1, 2 and 77: FQE 0.820, 0.756, 0.761 — it overestimates a greedy policy on
// this ε = 0.05 data (extrapolation to the actions the clinician rarely takes).
TEST(OpeTest, SepsisClinicianCohortFqeIsCloserThanTheBehavioursValue) {
  const sepsis::SepsisMdp mdp;
  const SepsisReferences refs = sepsis_references(mdp);
  RowMatrixD greedy = RowMatrixD::Zero(sepsis::kNumObsStates, sepsis::kNumActions);
  for (int o = 0; o < sepsis::kNumObsStates; ++o)
    greedy(o, refs.optimum.policy[static_cast<std::size_t>(o)]) = 1;
  const TablePolicy pi(greedy, sepsis::kObsDim, true);
  auto env = make_env("Sepsis-Sim-v2");
  RolloutSettings rs;
  rs.episodes = 1000;
  rs.seed = 77;
  rs.stochastic = true;
  rs.action_seed = rs.seed + kSepsisClinicianActionSeedOffset;
  const Dataset d = collect_episodes(*env, *make_sepsis_clinician(), rs, PolicyInput::kState);
  const double gamma = 0.99;
  auto infinite = [&](const sepsis::PolicyTable& t) {
    return sepsis::expected_start_value(mdp, sepsis::evaluate_discounted(mdp, t, gamma));
  };
  const double truth = infinite(sepsis::lift_observation_policy(greedy));
  const double clinician = infinite(refs.clinician);
  FqeSettings fs;
  fs.gamma = gamma;
  fs.iterations = 10000;
  const OpeResult f = fqe(d, pi, recorded_rewards(d), fs);
  std::cout << "clinician cohort: truth " << truth << ", clinician " << clinician << "; FQE "
            << f.estimate << " [" << f.ci_low << ", " << f.ci_high << "] (" << f.seconds << " s)\n";
  EXPECT_LT(std::abs(f.estimate - truth), std::abs(clinician - truth));
}

}  // namespace
}  // namespace batchirl
