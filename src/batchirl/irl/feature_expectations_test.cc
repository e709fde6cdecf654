#include "batchirl/irl/feature_expectations.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/eval/collect.h"
#include "batchirl/irl/dsfn_test_util.h"

namespace batchirl::irl {
namespace {

using testing::CartPoleFeatures;
using testing::CartPoleHandPolicy;
using testing::ChainPolicy;
using testing::TabularFeatures;

RowMatrixF onehot_states(int n, std::initializer_list<int> states) {
  RowMatrixF m = RowMatrixF::Zero(static_cast<Eigen::Index>(states.size()), n);
  Eigen::Index i = 0;
  for (int s : states) m(i++, s) = 1.0f;
  return m;
}

// Three episodes on 5 one-hot states: truncated, terminated, truncated.
Dataset three_episodes() {
  Dataset ds;
  ds.num_actions = 2;
  ds.observations.resize(0, 5);
  ds.next_observations.resize(0, 5);
  Episode e0;
  e0.observations = onehot_states(5, {0, 1, 2});
  e0.next_observations = onehot_states(5, {1, 2, 1});
  e0.actions = {1, 1, 0};
  e0.rewards = {0, 0, 0};
  e0.truncated = true;
  Episode e1;
  e1.observations = onehot_states(5, {2, 3});
  e1.next_observations = onehot_states(5, {3, 4});
  e1.actions = {1, 1};
  e1.rewards = {0, 0};
  e1.terminated = true;
  Episode e2;
  e2.observations = onehot_states(5, {4, 3});
  e2.next_observations = onehot_states(5, {3, 2});
  e2.actions = {0, 0};
  e2.rewards = {0, 0};
  e2.truncated = true;
  ds.append_episode(e0);
  ds.append_episode(e1);
  ds.append_episode(e2);
  return ds;
}

TEST(FeatureExpectationsTest, ExpertMuDiscountsEachEpisodeFromItsOwnStart) {
  Dataset ds = three_episodes();
  TabularFeatures phi(5, 2);  // index s·2 + a
  ExpertMuSettings s;
  s.gamma = 0.5;
  Eigen::VectorXd mu = expert_feature_expectations(ds, phi, s);
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(10);
  expected[1] = 1.0 / 3;   // e0 t0 (0,1)
  expected[3] = 0.5 / 3;   // e0 t1 (1,1)
  expected[4] = 0.25 / 3;  // e0 t2 (2,0)
  expected[5] = 1.0 / 3;   // e1 t0 (2,1): weight 1, not γ^3 (the global-index bug)
  expected[7] = 0.5 / 3;   // e1 t1 (3,1)
  expected[8] = 1.0 / 3;   // e2 t0 (4,0)
  expected[6] = 0.5 / 3;   // e2 t1 (3,0)
  EXPECT_TRUE(mu.isApprox(expected, 1e-12)) << mu.transpose();
  RowMatrixD per = episode_feature_sums(ds, phi, s);
  ASSERT_EQ(per.rows(), 3);
  EXPECT_DOUBLE_EQ(per(1, 5), 1.0);
  EXPECT_DOUBLE_EQ(per(1, 7), 0.5);
}

TEST(FeatureExpectationsTest, BootstrappedModeAddsDiscountedTailOnlyForTruncatedEpisodes) {
  Dataset ds = three_episodes();
  TabularFeatures phi(5, 2);
  ChainPolicy pi(5, 0.2, 0.6);
  Eigen::VectorXf bias(20);
  for (int j = 0; j < 20; ++j) bias[j] = 0.05f * static_cast<float>(j);
  const double gamma = 0.5, k = 3.0;
  DsfnModel model = testing::constant_model(5, 2, 10, bias, gamma, k);
  ExpertMuSettings plain{gamma, ExpertMuMode::kEmpirical};
  ExpertMuSettings boot{gamma, ExpertMuMode::kEmpiricalBootstrapped};
  RowMatrixD a = episode_feature_sums(ds, phi, plain);
  RowMatrixD b = episode_feature_sums(ds, phi, boot, &model, &pi);
  // Episode 0: T = 3, s_T = state 1; episode 2: T = 2, s_T = state 2; episode 1 terminated.
  const int T[3] = {3, 0, 2}, sT[3] = {1, -1, 2};
  for (int e = 0; e < 3; ++e)
    for (int j = 0; j < 10; ++j) {
      double tail = 0.0;
      if (sT[e] >= 0) {
        const double r = pi.right(sT[e]);
        tail = std::pow(gamma, T[e]) * k * ((1 - r) * bias[j] + r * bias[10 + j]);
      }
      EXPECT_NEAR(b(e, j), a(e, j) + tail, 1e-6) << e << " " << j;
    }
  EXPECT_TRUE(expert_feature_expectations(ds, phi, boot, &model, &pi)
                  .isApprox(b.colwise().mean().transpose()));
}

// Subsampled demonstrations: step j weighs γ^{t_j}·Σ_{k<gap} γ^k with its original t: it stands
// for the skipped steps after it, so μ_E keeps the scale of the whole episode's sum.
TEST(FeatureExpectationsTest, SubsampledExpertMuDiscountsByTheOriginalTimeSteps) {
  TabularFeatures phi(5, 2);  // index s·2 + a
  const double g = 0.5;
  ExpertMuSettings s{g, ExpertMuMode::kEmpirical};
  // One truncated episode on five one-hot states with 2 actions and zero rewards.
  auto one_episode = [](std::initializer_list<int> states, std::initializer_list<int> next,
                        std::vector<int32_t> a) {
    Dataset d;
    d.num_actions = 2;
    Episode ep;
    ep.observations = onehot_states(5, states);
    ep.next_observations = onehot_states(5, next);
    ep.rewards.assign(a.size(), 0.0);
    ep.actions = std::move(a);
    ep.truncated = true;
    d.append_episode(ep);
    return d;
  };
  // 7 steps on states 0 1 2 3 4 0 1, actions alternating 1 0 1 0 ...
  const Dataset whole =
      one_episode({0, 1, 2, 3, 4, 0, 1}, {1, 2, 3, 4, 0, 1, 2}, {1, 0, 1, 0, 1, 0, 1});
  const Dataset sub = subsample_episodes(whole, 3);  // t = 0, 3, 6
  ASSERT_EQ(sub.time_index, (std::vector<int64_t>{0, 3, 6}));
  const RowMatrixD per = episode_feature_sums(sub, phi, s);
  // By hand: (s0, a1) at t 0 and (s3, a0) at t 3 cover 3 steps each; (s1, a1) at t 6 is the
  // truncated last step and covers 1.
  const double g3 = 1 + g + g * g;
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(10);
  expected[0 * 2 + 1] = g3;
  expected[3 * 2 + 0] = std::pow(g, 3) * g3;
  expected[1 * 2 + 1] = std::pow(g, 6);
  EXPECT_TRUE(per.row(0).transpose().isApprox(expected, 1e-15)) << per;
  // Where (s, a) holds over each gap, the subsampled row is the whole episode's sum.
  const Dataset blocks =
      one_episode({2, 2, 2, 4, 4, 4, 1}, {2, 2, 4, 4, 4, 1, 0}, {1, 1, 1, 0, 0, 0, 1});
  EXPECT_TRUE(episode_feature_sums(subsample_episodes(blocks, 3), phi, s)
                  .isApprox(episode_feature_sums(blocks, phi, s), 1e-14));
  // Two episodes, the second with a gap of 2 after a start at t = 4: discounting runs from its
  // first stored step (γ^0, then γ^2), on the footing of μ^π read out at each episode's start.
  Dataset two = sub;
  Episode late = sub.episode(0);
  late.time_steps = {4, 6, 7};
  two.append_episode(late);
  const RowMatrixD per2 = episode_feature_sums(two, phi, s);
  Eigen::VectorXd e2 = Eigen::VectorXd::Zero(10);
  e2[1] += 1.0 + g;
  e2[6] += g * g;
  e2[3] += g * g * g;
  EXPECT_TRUE(per2.row(1).transpose().isApprox(e2, 1e-15)) << per2;
  EXPECT_TRUE(expert_feature_expectations(two, phi, s)
                  .isApprox((per2.row(0) + per2.row(1)).transpose() / 2, 1e-15));
  // The bootstrap tail of a truncated subsampled episode is γ^(t_last + 1)·μ(s'_last).
  ChainPolicy pi(5, 0.2, 0.6);
  Eigen::VectorXf bias(20);
  for (int j = 0; j < 20; ++j) bias[j] = 0.05f * static_cast<float>(j);
  DsfnModel model = testing::constant_model(5, 2, 10, bias, g, 1.0);
  const RowMatrixD boot =
      episode_feature_sums(sub, phi, {g, ExpertMuMode::kEmpiricalBootstrapped}, &model, &pi);
  const double r = pi.right(2);  // s'_last = state 2
  for (int j = 0; j < 10; ++j)
    EXPECT_NEAR(boot(0, j) - per(0, j), std::pow(g, 7) * ((1 - r) * bias[j] + r * bias[10 + j]),
                1e-7)
        << j;
}

TEST(FeatureExpectationsTest, ExpertMuRejectsBadInput) {
  Dataset ds = three_episodes();
  TabularFeatures phi(5, 2);
  ExpertMuSettings boot{0.99, ExpertMuMode::kEmpiricalBootstrapped};
  EXPECT_THROW(expert_feature_expectations(ds, phi, boot), Error);  // no model
  ChainPolicy pi(5, 0.2, 0.6);
  DsfnModel model = testing::constant_model(5, 2, 10, Eigen::VectorXf::Zero(20), 0.9, 1.0);
  EXPECT_THROW(expert_feature_expectations(ds, phi, boot, &model, &pi), Error);  // gamma differs
  EXPECT_THROW(expert_feature_expectations(ds, phi, {1.0}), Error);
  EXPECT_THROW(expert_feature_expectations(ds.empty_like(), phi), Error);
  TabularFeatures wrong(6, 2);
  EXPECT_THROW(expert_feature_expectations(ds, wrong), Error);
  Dataset cont = ds;
  cont.action_kind = ActionKind::kContinuous;
  EXPECT_THROW(expert_feature_expectations(cont, phi), Error);
}

// A deterministic policy in a deterministic simulator: Monte Carlo with the time limit (horizon
// 0) is exactly the empirical μ_E of the demonstrations collected from the same seeds.
TEST(FeatureExpectationsTest, MonteCarloWithTimeLimitEqualsEmpiricalMuOfSameEpisodes) {
  auto env = make_env("CartPole-v0");
  CartPoleHandPolicy pi;
  CartPoleFeatures phi;
  RolloutSettings collect;
  collect.episodes = 5;
  collect.seed = 20;
  Dataset data = collect_episodes(*env, pi, collect);  // greedy
  std::vector<uint64_t> seeds{20, 21, 22, 23, 24};
  MonteCarloSettings mc;
  mc.stochastic = false;
  Eigen::VectorXd ref = monte_carlo_mu_from_seeds(*env, pi, phi, seeds, mc);
  Eigen::VectorXd emp = expert_feature_expectations(data, phi);
  EXPECT_TRUE(ref.isApprox(emp, 1e-12)) << ref.transpose() << "\n" << emp.transpose();
  // The action one-hots sum to Σ_{t<L} γ^t = (1 − γ^L)/(1 − γ) per episode.
  double expected = 0.0;
  for (int e = 0; e < data.num_episodes(); ++e)
    expected += (1 - std::pow(0.99, data.episode_length(e))) / 0.01 / data.num_episodes();
  EXPECT_NEAR(ref[4] + ref[5], expected, 1e-9);
}

TEST(FeatureExpectationsTest, MonteCarloHorizonIgnoresTimeLimit) {
  auto env = make_env("CartPole-v0");
  CartPoleHandPolicy pi;
  CartPoleFeatures phi;
  std::vector<uint64_t> seeds{3};
  MonteCarloSettings mc;
  mc.stochastic = false;
  mc.horizon = 600;
  Eigen::VectorXd mu = monte_carlo_mu_from_seeds(*env, pi, phi, seeds, mc);
  // The hand policy balances: 600 steps, past CartPole-v0's 200-step limit.
  EXPECT_NEAR(mu[4] + mu[5], (1 - std::pow(0.99, 600)) / 0.01, 1e-9);
  mc.horizon = 0;
  Eigen::VectorXd mu200 = monte_carlo_mu_from_seeds(*env, pi, phi, seeds, mc);
  EXPECT_NEAR(mu200[4] + mu200[5], (1 - std::pow(0.99, 200)) / 0.01, 1e-9);
}

TEST(FeatureExpectationsTest, MonteCarloFromStatesAndStateActionAreConsistent) {
  auto env = make_env("CartPole-v0");
  CartPoleHandPolicy pi;
  CartPoleFeatures phi;
  MonteCarloSettings mc;
  mc.stochastic = false;
  mc.horizon = 300;
  env->reset(5);
  RowMatrixD states(1, 4);
  for (int j = 0; j < 4; ++j) states(0, j) = env->state()[j];
  std::vector<uint64_t> seeds{5};
  Eigen::VectorXd from_seed = monte_carlo_mu_from_seeds(*env, pi, phi, seeds, mc);
  Eigen::VectorXd from_state = monte_carlo_mu_from_states(*env, pi, phi, states, mc);
  EXPECT_TRUE(from_seed.isApprox(from_state, 1e-12));
  // μ(s,a) = φ(s,a) + γ·μ^π(s′) with one step less of horizon.
  for (int32_t a : {0, 1}) {
    std::vector<int32_t> act{a};
    RowMatrixD sa = monte_carlo_mu_sa(*env, pi, phi, states, act, mc);
    std::vector<double> st(states.data(), states.data() + 4);
    env->set_state(st, 0);
    RowMatrixF obs(1, 4);
    for (int j = 0; j < 4; ++j) obs(0, j) = env->observation()[j];
    RowMatrixD f;
    phi.features(obs, act, f);
    env->step(a);
    RowMatrixD next(1, 4);
    for (int j = 0; j < 4; ++j) next(0, j) = env->state()[j];
    MonteCarloSettings shorter = mc;
    shorter.horizon = mc.horizon - 1;
    Eigen::VectorXd rest = monte_carlo_mu_from_states(*env, pi, phi, next, shorter);
    EXPECT_TRUE(sa.row(0).transpose().isApprox(f.row(0).transpose() + 0.99 * rest, 1e-12));
  }
  EXPECT_THROW(monte_carlo_mu_sa(*env, pi, phi, states, std::vector<int32_t>{2}, mc), Error);
  EXPECT_THROW(monte_carlo_mu_from_seeds(*env, pi, phi, std::vector<uint64_t>{}, mc), Error);
  TabularFeatures wrong(5, 2);
  EXPECT_THROW(monte_carlo_mu_from_seeds(*env, pi, wrong, seeds, mc), Error);
}

}  // namespace
}  // namespace batchirl::irl
