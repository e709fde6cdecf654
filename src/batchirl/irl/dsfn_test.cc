#include "batchirl/irl/dsfn.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <utility>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/irl/dsfn_test_util.h"
#include "batchirl/irl/feature_expectations.h"

namespace batchirl::irl {
namespace {

using testing::CartPoleFeatures;
using testing::CartPoleHandPolicy;
using testing::Chain;
using testing::ChainPolicy;
using testing::TabularFeatures;

RowMatrixF onehot_rows(int n, std::initializer_list<int> states) {
  RowMatrixF m = RowMatrixF::Zero(static_cast<Eigen::Index>(states.size()), n);
  Eigen::Index i = 0;
  for (int s : states) m(i++, s) = 1.0f;
  return m;
}

TEST(DsfnTest, TdTargetsBootstrapOnTruncationButNotTermination) {
  // Two actions, d = 2. Rows: plain, truncated-last (flag not passed: bootstraps), terminated.
  RowMatrixF phi(3, 2), probs(3, 2), next_head(3, 4), y;
  phi << 1, 2, 3, 4, 5, 6;
  probs << 0.25f, 0.75f, 1, 0, 0.5f, 0.5f;
  next_head << 10, 20, 30, 40, 1, 2, 3, 4, 7, 7, 7, 7;
  const std::vector<uint8_t> terminated{0, 0, 1};
  dsfn_td_targets(phi, probs, next_head, terminated, 0.5, 1.0, y);
  // Row 0: φ + γ(0.25·(10,20) + 0.75·(30,40)) = (1,2) + 0.5·(25,35).
  EXPECT_FLOAT_EQ(y(0, 0), 1 + 0.5f * 25);
  EXPECT_FLOAT_EQ(y(0, 1), 2 + 0.5f * 35);
  EXPECT_FLOAT_EQ(y(1, 0), 3 + 0.5f * 1);
  EXPECT_FLOAT_EQ(y(1, 1), 4 + 0.5f * 2);
  EXPECT_FLOAT_EQ(y(2, 0), 5);  // terminated: φ only
  EXPECT_FLOAT_EQ(y(2, 1), 6);
  // Scaled head: φ enters as (1−γ)φ.
  dsfn_td_targets(phi, probs, next_head, terminated, 0.5, 0.5, y);
  EXPECT_FLOAT_EQ(y(0, 0), 0.5f + 0.5f * 25);
  EXPECT_FLOAT_EQ(y(2, 1), 3);
  EXPECT_THROW(dsfn_td_targets(phi, probs, next_head.leftCols(3), terminated, 0.5, 1.0, y), Error);
}

TEST(DsfnTest, ModelTdLossUsesFullPolicyExpectationAndTerminationFlag) {
  // μθ(s,a) = k·bias_a for every s; π(right|s) depends on s, so the expectation over π(·|s′)
  // must use each transition's own s′.
  const int n = 3, d = 6;
  const double gamma = 0.9, k = 2.0;
  Eigen::VectorXf bias(2 * d);
  for (int j = 0; j < 2 * d; ++j) bias[j] = 0.1f * static_cast<float>(j + 1);
  DsfnModel model = testing::constant_model(n, 2, d, bias, gamma, k);
  TabularFeatures phi(n, 2);
  ChainPolicy pi(n, 0.2, 0.8);
  Dataset ds;
  ds.num_actions = 2;
  ds.observations.resize(0, n);
  ds.next_observations.resize(0, n);
  Episode e1;  // truncated: its last transition bootstraps
  e1.observations = onehot_rows(n, {0, 1});
  e1.next_observations = onehot_rows(n, {1, 2});
  e1.actions = {1, 1};
  e1.rewards = {0, 0};
  e1.truncated = true;
  Episode e2;  // terminated (and truncated: terminated wins)
  e2.observations = onehot_rows(n, {2, 1});
  e2.next_observations = onehot_rows(n, {1, 0});
  e2.actions = {0, 0};
  e2.rewards = {0, 0};
  e2.terminated = e2.truncated = true;
  ds.append_episode(e1);
  ds.append_episode(e2);

  double expected = 0.0;
  const int s_[4] = {0, 1, 2, 1}, a_[4] = {1, 1, 0, 0}, s2_[4] = {1, 2, 1, 0};
  const bool term[4] = {false, false, false, true};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < d; ++j) {
      const double mu = k * bias[a_[i] * d + j];
      double y = (j == s_[i] * 2 + a_[i]) ? 1.0 : 0.0;
      if (!term[i]) {
        const double r = pi.right(s2_[i]);
        y += gamma * ((1 - r) * k * bias[j] + r * k * bias[d + j]);
      }
      expected += (mu - y) * (mu - y);
    }
  }
  expected /= 4;
  EXPECT_NEAR(model.td_loss(ds, phi, pi), expected, 1e-5 * expected);

  // mu / mu_state / mu_of_policy of the constant model.
  RowMatrixF obs = onehot_rows(n, {0, 2});
  const std::vector<int32_t> acts{1, 0};
  RowMatrixD m = model.mu(obs, acts);
  EXPECT_NEAR(m(0, 3), k * bias[d + 3], 1e-6);
  EXPECT_NEAR(m(1, 3), k * bias[3], 1e-6);
  Eigen::VectorXd mp = model.mu_of_policy(obs, pi);
  const double r0 = pi.right(0), r2 = pi.right(2);
  EXPECT_NEAR(
      mp[1],
      0.5 * k * ((1 - r0) * bias[1] + r0 * bias[d + 1] + (1 - r2) * bias[1] + r2 * bias[d + 1]),
      1e-6);
}

TEST(DsfnTest, EpisodeInitialObservationsAreFirstRows) {
  Dataset ds = testing::chain_dataset(Chain{}, 4, 6, 3);
  RowMatrixF s0 = episode_initial_observations(ds);
  ASSERT_EQ(s0.rows(), 4);
  for (int e = 0; e < 4; ++e) EXPECT_TRUE(s0.row(e) == ds.observations.row(ds.episode_begin(e)));
}

// Off-policy evaluation on a tabular chain: data from a uniform behaviour policy, π different,
// compared with the exact solution of (I − γP^π)μ = φ at every (s,a).
TEST(DsfnTest, MatchesExactChainFeatureExpectations) {
  const Chain chain;
  const double gamma = 0.9;
  Dataset data = testing::chain_dataset(chain, 80, 12, 1);
  Split split = split_episodes(data, {0.7, 2});
  TabularFeatures phi(chain.n, 2);
  ChainPolicy pi(chain.n, 0.3, 0.8);
  DsfnSettings s;
  s.gamma = gamma;
  s.max_iterations = 6000;
  s.delta = 0.0;  // run all iterations
  s.seed = 4;
  DsfnModel model = Dsfn::fit(split.train, split.validation, phi, pi, s);
  const Eigen::MatrixXd exact = testing::chain_exact_mu(chain, pi, gamma);
  RowMatrixF obs = RowMatrixF::Zero(2 * chain.n, chain.n);
  std::vector<int32_t> acts;
  for (int st = 0; st < chain.n; ++st)
    for (int a = 0; a < 2; ++a) {
      obs(2 * st + a, st) = 1;
      acts.push_back(a);
    }
  RowMatrixD got = model.mu(obs, acts);
  const double max_err = (got - exact).cwiseAbs().maxCoeff();
  const double rel = (got - exact).norm() / exact.norm();
  std::printf(
      "chain: max |mu - exact| = %.4f (max entry %.3f), relative Frobenius %.4f, "
      "val td %.3g, %.2f s\n",
      max_err, exact.maxCoeff(), rel, model.info().val_loss, model.info().seconds);
  EXPECT_LT(max_err, 0.15);
  EXPECT_LT(rel, 0.03);
  // μ^π from every state, uniformly weighted.
  RowMatrixF starts = RowMatrixF::Identity(chain.n, chain.n);
  Eigen::VectorXd mu_pi = model.mu_of_policy(starts, pi);
  Eigen::VectorXd exact_pi = Eigen::VectorXd::Zero(2 * chain.n);
  for (int st = 0; st < chain.n; ++st)
    exact_pi += ((1 - pi.right(st)) * exact.row(2 * st) + pi.right(st) * exact.row(2 * st + 1))
                    .transpose() /
                chain.n;
  EXPECT_LT((mu_pi - exact_pi).cwiseAbs().maxCoeff(), 0.1);
}

// On-policy CartPole-v0 data from a stochastic hand policy vs Monte-Carlo μ^π that ignores the
// time limit (DSFN bootstraps past truncation, so it estimates the infinite-horizon μ).
TEST(DsfnTest, CartPoleMatchesMonteCarlo) {
  auto env = make_env("CartPole-v0");
  CartPoleHandPolicy pi;
  CartPoleFeatures phi;
  RolloutSettings collect;
  collect.episodes = 10;
  collect.seed = 100;
  collect.stochastic = true;
  Dataset data = collect_episodes(*env, pi, collect);
  Split split = split_episodes(data, {0.7, 0});
  DsfnSettings s;  // thesis defaults: 50 000 iterations (about 2 s here)
  s.delta = 0.0;
  s.seed = 1;
  DsfnModel model = Dsfn::fit(split.train, split.validation, phi, pi, s);
  Eigen::VectorXd dsfn = model.mu_of_policy(episode_initial_observations(data), pi);

  std::vector<uint64_t> seeds;
  for (int k = 0; k < collect.episodes; ++k) seeds.push_back(collect.seed + k);
  MonteCarloSettings mc;
  mc.horizon = 1000;  // γ^1000 ≈ 4e-5
  mc.rollouts_per_start = 10;
  mc.seed = 7;
  Eigen::VectorXd ref = monte_carlo_mu_from_seeds(*env, pi, phi, seeds, mc);
  // The empirical μ stops at the time limit (every episode here is truncated at 200), so it
  // misses ≈ γ^200 ≈ 13% of the infinite-horizon μ; bootstrapping its tail with DSFN fixes that.
  Eigen::VectorXd empirical = expert_feature_expectations(data, phi);
  ExpertMuSettings boot;
  boot.mode = ExpertMuMode::kEmpiricalBootstrapped;
  Eigen::VectorXd bootstrapped = expert_feature_expectations(data, phi, boot, &model, &pi);
  const double rel = (dsfn - ref).norm() / ref.norm();
  const double rel_emp = (empirical - ref).norm() / ref.norm();
  const double rel_boot = (bootstrapped - ref).norm() / ref.norm();
  std::printf(
      "cartpole: mean length %.1f, relative error vs MC: dsfn %.4f, empirical %.4f, "
      "bootstrapped %.4f; val td %.3g, %lld it, %.2f s\n",
      static_cast<double>(data.num_transitions()) / data.num_episodes(), rel, rel_emp, rel_boot,
      model.info().val_loss, static_cast<long long>(model.info().iterations), model.info().seconds);
  EXPECT_LT(rel, 0.04);
  EXPECT_GT(rel_emp, 0.1);
  EXPECT_LT(rel_boot, 0.04);
}

TEST(DsfnTest, StopsAtFirstCheckBelowDeltaAndKeepsThoseWeights) {
  Dataset data = testing::chain_dataset(Chain{}, 20, 8, 5);
  Split split = split_episodes(data, {0.7, 0});
  TabularFeatures phi(5, 2);
  ChainPolicy pi(5, 0.3, 0.8);
  DsfnSettings s;
  s.max_iterations = 1000;
  s.eval_every = 100;
  s.delta = 1e9;  // met at the first check
  DsfnModel m = Dsfn::fit(split.train, split.validation, phi, pi, s);
  EXPECT_EQ(m.info().iterations, 100);
  EXPECT_TRUE(m.info().converged);
  ASSERT_EQ(m.info().checks.size(), 1u);
  // The reported loss is the kept model's own validation TD loss.
  EXPECT_NEAR(m.td_loss(split.validation, phi, pi), m.info().val_loss, 1e-4 * m.info().val_loss);

  s.delta = 0.0;  // never met: runs to max_iterations, checks every eval_every
  s.max_iterations = 350;
  DsfnModel m2 = Dsfn::fit(split.train, split.validation, phi, pi, s);
  EXPECT_EQ(m2.info().iterations, 350);
  EXPECT_FALSE(m2.info().converged);
  ASSERT_EQ(m2.info().checks.size(), 4u);  // 100, 200, 300 and the final 350
  EXPECT_EQ(m2.info().checks.back().iteration, 350);

  // A threshold between two observed losses stops at the first check below it.
  s.max_iterations = 2000;
  DsfnModel m3 = Dsfn::fit(split.train, split.validation, phi, pi, s);
  const auto& c = m3.info().checks;
  ASSERT_GE(c.size(), 5u);
  double first = c[0].val_loss;
  int stop = -1;
  for (std::size_t i = 1; i < c.size(); ++i)
    if (c[i].val_loss < 0.5 * first) {
      stop = static_cast<int>(i);
      break;
    }
  ASSERT_GE(stop, 1) << "loss never halved";
  s.delta = 0.5 * first;
  DsfnModel m4 = Dsfn::fit(split.train, split.validation, phi, pi, s);
  EXPECT_EQ(m4.info().iterations, c[stop].iteration);
  EXPECT_TRUE(m4.info().converged);
  // The weights kept are those after exactly that many iterations.
  s.delta = 0.0;
  s.max_iterations = c[stop].iteration;
  DsfnModel m5 = Dsfn::fit(split.train, split.validation, phi, pi, s);
  EXPECT_TRUE(m4.network().params() == m5.network().params());
  EXPECT_DOUBLE_EQ(m4.info().val_loss, c[stop].val_loss);
}

TEST(DsfnTest, ReproducibleForASeed) {
  Dataset data = testing::chain_dataset(Chain{}, 20, 8, 6);
  Split split = split_episodes(data, {0.7, 0});
  TabularFeatures phi(5, 2);
  ChainPolicy pi(5, 0.3, 0.8);
  DsfnSettings s;
  s.max_iterations = 300;
  s.eval_every = 100;
  s.seed = 9;
  DsfnModel a = Dsfn::fit(split.train, split.validation, phi, pi, s);
  DsfnModel b = Dsfn::fit(split.train, split.validation, phi, pi, s);
  EXPECT_TRUE(a.network().params() == b.network().params());
  EXPECT_EQ(a.info().val_loss, b.info().val_loss);
  s.seed = 10;
  DsfnModel c = Dsfn::fit(split.train, split.validation, phi, pi, s);
  EXPECT_FALSE(a.network().params() == c.network().params());
}

TEST(DsfnTest, EstimatorReadsOutOverAllEpisodeStarts) {
  Dataset data = testing::chain_dataset(Chain{}, 10, 8, 8);
  Split split = split_episodes(data, {0.7, 0});
  TabularFeatures phi(5, 2);
  ChainPolicy pi(5, 0.3, 0.8);
  DsfnSettings s;
  s.max_iterations = 200;
  DsfnEstimator est(split.train, split.validation, phi, s);
  Eigen::VectorXd mu = est.estimate(pi);
  EXPECT_EQ(est.initial_observations().rows(), 10);
  EXPECT_TRUE(mu.isApprox(est.last_model().mu_of_policy(est.initial_observations(), pi)));
}

TEST(DsfnTest, RejectsBadInput) {
  Dataset data = testing::chain_dataset(Chain{}, 10, 8, 8);
  Split split = split_episodes(data, {0.7, 0});
  TabularFeatures phi(5, 2);
  ChainPolicy pi(5, 0.3, 0.8);
  DsfnSettings s;
  s.max_iterations = 10;
  auto message = [&](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto fit = [&](const Dataset& tr, const Dataset& va, const FeatureMap& f, const Policy& p,
                 const DsfnSettings& st) { return Dsfn::fit(tr, va, f, p, st); };
  EXPECT_NE(message([&] {
              fit(split.train.empty_like(), split.validation, phi, pi, s);
            }).find("train data is empty"),
            std::string::npos);
  EXPECT_NE(message([&] {
              fit(split.train, split.validation.empty_like(), phi, pi, s);
            }).find("validation data is empty"),
            std::string::npos);
  TabularFeatures phi_wrong_obs(6, 2);
  EXPECT_NE(
      message([&] { fit(split.train, split.validation, phi_wrong_obs, pi, s); }).find("obs_dim"),
      std::string::npos);
  TabularFeatures phi_wrong_actions(5, 3);
  EXPECT_NE(message([&] {
              fit(split.train, split.validation, phi_wrong_actions, pi, s);
            }).find("num_actions"),
            std::string::npos);
  ChainPolicy pi_wrong(6, 0.3, 0.8);
  EXPECT_NE(message([&] { fit(split.train, split.validation, phi, pi_wrong, s); }).find("policy"),
            std::string::npos);
  Dataset cont = split.train;
  cont.action_kind = ActionKind::kContinuous;
  EXPECT_NE(message([&] { fit(cont, split.validation, phi, pi, s); }).find("continuous"),
            std::string::npos);
  for (double g : {1.0, -0.1, 1.5}) {
    DsfnSettings bad = s;
    bad.gamma = g;
    EXPECT_NE(
        message([&] { fit(split.train, split.validation, phi, pi, bad); }).find("settings.gamma"),
        std::string::npos);
  }
  DsfnSettings bad = s;
  bad.batch_size = 0;
  EXPECT_NE(message([&] {
              fit(split.train, split.validation, phi, pi, bad);
            }).find("settings.batch_size"),
            std::string::npos);
  bad = s;
  bad.tau = 0.0;
  EXPECT_NE(message([&] { fit(split.train, split.validation, phi, pi, bad); }).find("settings.tau"),
            std::string::npos);
  bad = s;
  bad.eval_every = 0;
  EXPECT_NE(message([&] {
              fit(split.train, split.validation, phi, pi, bad);
            }).find("settings.eval_every"),
            std::string::npos);
  DsfnModel m = fit(split.train, split.validation, phi, pi, s);
  EXPECT_THROW(m.mu(RowMatrixF::Zero(2, 4), std::vector<int32_t>{0, 1}), Error);
  EXPECT_THROW(m.mu(RowMatrixF::Zero(2, 5), std::vector<int32_t>{0, 2}), Error);
  EXPECT_THROW(m.mu_of_policy(RowMatrixF::Zero(0, 5), pi), Error);
}

// Thesis sizes on CartPole-v0: 10 episodes, d = 6 and d = 66 (as TRIL's 64 features + onehot(a)),
// both head forms, a learning curve (seed 1) and 3 seeds at 50 000 iterations; prints errors
// against Monte Carlo and wall times. About a minute: run with --gtest_also_run_disabled_tests.
class WideFeatures : public FeatureMap {
 public:
  int dim() const override { return 66; }
  int num_actions() const override { return 2; }
  int obs_dim() const override { return 4; }
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override {
    out = RowMatrixD::Zero(obs.rows(), 66);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      for (int j = 0; j < 64; ++j) {
        double u = 0.0;
        for (int c = 0; c < 4; ++c) u += std::sin(1.3 * j + 0.7 * c) * obs(i, c) * (1 + c % 2);
        out(i, j) = 0.5 * (std::tanh(u + 0.1 * j - 3.2) + 1.0);
      }
      out(i, 64 + actions[i]) = 1.0;
    }
  }
  std::string name() const override { return "wide66"; }
};

TEST(DsfnTest, DISABLED_ThesisSizeCartPoleTiming) {
  auto env = make_env("CartPole-v0");
  CartPoleHandPolicy pi;
  RolloutSettings collect;
  collect.episodes = 10;
  collect.seed = 100;
  collect.stochastic = true;
  Dataset data = collect_episodes(*env, pi, collect);
  Split split = split_episodes(data, {0.7, 0});
  std::vector<uint64_t> seeds;
  for (int k = 0; k < collect.episodes; ++k) seeds.push_back(collect.seed + k);
  MonteCarloSettings mc;
  mc.horizon = 1000;
  mc.rollouts_per_start = 10;
  for (int wide = 0; wide < 2; ++wide) {
    CartPoleFeatures small;
    WideFeatures big;
    const FeatureMap& phi = wide ? static_cast<const FeatureMap&>(big) : small;
    Eigen::VectorXd ref = monte_carlo_mu_from_seeds(*env, pi, phi, seeds, mc);
    Eigen::VectorXd emp = expert_feature_expectations(data, phi);
    for (bool scaled : {true, false})
      for (auto [iters, seed] : std::vector<std::pair<int64_t, uint64_t>>{
               {5000, 1}, {10000, 1}, {20000, 1}, {50000, 1}, {50000, 2}, {50000, 3}}) {
        DsfnSettings s;
        s.scale_by_one_minus_gamma = scaled;
        s.max_iterations = iters;
        s.seed = seed;
        DsfnModel m = Dsfn::fit(split.train, split.validation, phi, pi, s);
        Eigen::VectorXd est = m.mu_of_policy(episode_initial_observations(data), pi);
        ExpertMuSettings boot;
        boot.mode = ExpertMuMode::kEmpiricalBootstrapped;
        Eigen::VectorXd eb = expert_feature_expectations(data, phi, boot, &m, &pi);
        std::printf(
            "d=%d scaled=%d: %lld it in %.2f s (converged %d, val td %.4g); rel err vs "
            "MC: dsfn %.4f, empirical %.4f, bootstrapped %.4f\n",
            phi.dim(), scaled, static_cast<long long>(m.info().iterations), m.info().seconds,
            m.info().converged, m.info().val_loss, (est - ref).norm() / ref.norm(),
            (emp - ref).norm() / ref.norm(), (eb - ref).norm() / ref.norm());
      }
  }
}

// The target network's lag decays as γ^(τ·iterations): the same τ·T with a faster τ and fewer
// iterations should estimate μ as well in a fifth of the time. Prints the relative error against
// Monte Carlo for τ·T = 500 (the thesis's 0.01 × 50 000) at τ = 0.01, 0.025, 0.05 and 0.1, and for
// a quarter of the iterations at τ = 0.01 and 0.04, on the small and the wide feature map, 3 seeds
// each (run by hand; the numbers are in the README).
TEST(DsfnTest, DISABLED_EqualTargetLagFewerIterations) {
  auto env = make_env("CartPole-v0");
  CartPoleHandPolicy pi;
  RolloutSettings collect;
  collect.episodes = 10;
  collect.seed = 100;
  collect.stochastic = true;
  Dataset data = collect_episodes(*env, pi, collect);
  Split split = split_episodes(data, {0.7, 0});
  std::vector<uint64_t> seeds;
  for (int k = 0; k < collect.episodes; ++k) seeds.push_back(collect.seed + k);
  MonteCarloSettings mc;
  mc.horizon = 1000;
  mc.rollouts_per_start = 10;
  for (int wide = 0; wide < 2; ++wide) {
    CartPoleFeatures small;
    WideFeatures big;
    const FeatureMap& phi = wide ? static_cast<const FeatureMap&>(big) : small;
    const Eigen::VectorXd ref = monte_carlo_mu_from_seeds(*env, pi, phi, seeds, mc);
    // τ·T = 500 at four τ, and the quarter caps of the strict-batch ablation at the thesis's τ
    // (τ·T = 125) and at 4τ (500 again).
    const std::vector<std::pair<double, int64_t>> runs = {
        {0.01, 50000}, {0.025, 20000}, {0.05, 10000}, {0.1, 5000}, {0.01, 12500}, {0.04, 12500}};
    for (auto [tau, iters] : runs) {
      double err = 0, secs = 0;
      for (uint64_t seed : {1, 2, 3}) {
        DsfnSettings s;
        s.tau = tau;
        s.max_iterations = iters;
        s.delta = 0.0;
        s.seed = seed;
        DsfnModel m = Dsfn::fit(split.train, split.validation, phi, pi, s);
        const Eigen::VectorXd est = m.mu_of_policy(episode_initial_observations(data), pi);
        err += (est - ref).norm() / ref.norm() / 3;
        secs += m.info().seconds / 3;
      }
      std::printf("d=%d tau=%.3f iterations=%lld: rel err vs MC %.4f (mean of 3 seeds), %.2f s\n",
                  phi.dim(), tau, static_cast<long long>(iters), err, secs);
    }
  }
}

}  // namespace
}  // namespace batchirl::irl
