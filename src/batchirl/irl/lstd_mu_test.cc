#include "batchirl/irl/lstd_mu.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "batchirl/core/error.h"
#include "batchirl/irl/dsfn_test_util.h"
#include "batchirl/irl/feature_expectations.h"

namespace batchirl::irl {
namespace {

using testing::Chain;
using testing::chain_dataset;
using testing::chain_exact_mu;
using testing::ChainPolicy;
using testing::state_of;
using testing::TabularFeatures;

RowMatrixF onehot_obs(int n, int s) {
  RowMatrixF o = RowMatrixF::Zero(1, n);
  o(0, s) = 1.0f;
  return o;
}

// μ(s,a) from the model for every tabular (s,a), as rows s·2+a.
Eigen::MatrixXd model_table(const LstdMuModel& m, int n) {
  Eigen::MatrixXd out(2 * n, m.dim());
  for (int s = 0; s < n; ++s)
    for (int a = 0; a < 2; ++a) {
      const int32_t act = a;
      out.row(2 * s + a) = m.mu(onehot_obs(n, s), std::span<const int32_t>(&act, 1)).row(0);
    }
  return out;
}

// Every (s,a) of the chain visited by a uniformly random behaviour, episodes cut at 6 steps.
struct ChainFixture {
  Chain chain{5};
  Dataset data = chain_dataset(chain, 400, 6, 11);
  std::shared_ptr<TabularFeatures> phi = std::make_shared<TabularFeatures>(5, 2);
};

TEST(LstdMu, TabularChainEqualsExactMuOffPolicyWithExpectationOverPi) {
  ChainFixture f;
  ChainPolicy pi(5, 0.2, 0.9);  // stochastic, and not the behaviour policy
  const double gamma = 0.9;
  // ε = 0: with tabular features and deterministic dynamics the empirical model is the true one,
  // so LSTD-μ is exact up to rounding. Truncated transitions must bootstrap for this to hold.
  // Tolerance 1e-6: policies hand over float32 probabilities (relative error ~6e-8), which
  // (I − γP)⁻¹ amplifies by up to 1/(1−γ) = 10.
  LstdMuSettings s;
  s.gamma = gamma;
  s.ridge = 0.0;
  LstdMu lstd(f.data, f.phi, nullptr, s);
  LstdMuModel m = lstd.fit(pi);
  EXPECT_FALSE(m.info().fallback);
  EXPECT_EQ(m.info().rank, 10);
  const Eigen::MatrixXd exact = chain_exact_mu(f.chain, pi, gamma);
  EXPECT_LT((model_table(m, 5) - exact).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(m.info().residual, 1e-12);

  // The authors' ε = 0.01 on sums over ~2400 transitions: a bias of a few 1e-3 at most.
  s.ridge = 0.01;
  LstdMuModel r = LstdMu(f.data, f.phi, nullptr, s).fit(pi);
  EXPECT_LT((model_table(r, 5) - exact).cwiseAbs().maxCoeff(), 5e-3);

  // The same fit from explicit next-action probabilities.
  RowMatrixF probs;
  pi.probabilities(f.data.next_observations, probs);
  LstdMuModel m2 = lstd.fit_next_probs(probs);
  EXPECT_LT((m2.xi() - m.xi()).cwiseAbs().maxCoeff(), 1e-12);

  // μ^π over the episode-initial states.
  const RowMatrixF s0 = episode_initial_observations(f.data);
  Eigen::VectorXd want = Eigen::VectorXd::Zero(10);
  for (Eigen::Index i = 0; i < s0.rows(); ++i) {
    const int st = state_of(s0, i);
    want += (1 - pi.right(st)) * exact.row(2 * st).transpose() +
            pi.right(st) * exact.row(2 * st + 1).transpose();
  }
  want /= static_cast<double>(s0.rows());
  EXPECT_LT((m.mu_of_policy(s0, pi) - want).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(LstdMu, AgreesWithMonteCarloRolloutsOnTheChain) {
  ChainFixture f;
  ChainPolicy pi(5, 0.3, 0.8);
  LstdMuSettings s;
  s.gamma = 0.9;
  LstdMuModel m = LstdMu(f.data, f.phi, nullptr, s).fit(pi);
  // Monte Carlo from (s,a) = (1, left): 4000 rollouts of 120 steps (γ^120 < 4e-6).
  Pcg64 rng(5);
  const int rollouts = 4000;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(10), sq = Eigen::VectorXd::Zero(10);
  for (int k = 0; k < rollouts; ++k) {
    Eigen::VectorXd g = Eigen::VectorXd::Zero(10);
    int st = 1, a = 0;
    double disc = 1.0;
    for (int t = 0; t < 120; ++t) {
      g[2 * st + a] += disc;
      if (f.chain.terminal(st, a)) break;
      st = f.chain.next(st, a);
      a = rng.uniform() < pi.right(st) ? 1 : 0;
      disc *= s.gamma;
    }
    sum += g;
    sq += g.cwiseProduct(g);
  }
  const Eigen::VectorXd mean = sum / rollouts;
  const Eigen::VectorXd se =
      ((sq / rollouts - mean.cwiseProduct(mean)) / rollouts).cwiseMax(0.0).cwiseSqrt();
  const int32_t left = 0;
  const Eigen::VectorXd lstd = m.mu(onehot_obs(5, 1), std::span<const int32_t>(&left, 1)).row(0);
  // Within 4 standard errors (plus the ε bias, < 1e-3) in every component.
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(lstd[k], mean[k], 4 * se[k] + 2e-3) << "component " << k;
}

TEST(LstdMu, BootstrapStopsExactlyAtTrueTerminals) {
  ChainFixture f;
  ChainPolicy pi(5, 0.5, 0.5);
  LstdMuSettings s;
  s.gamma = 0.9;
  s.ridge = 0.0;
  const LstdMuModel m = LstdMu(f.data, f.phi, nullptr, s).fit(pi);
  // From (4, right) the chain terminates: μ = φ(4, right) alone.
  Eigen::VectorXd want = Eigen::VectorXd::Zero(10);
  want[9] = 1.0;
  EXPECT_LT((model_table(m, 5).row(9).transpose() - want).cwiseAbs().maxCoeff(), 1e-9);

  // What a terminal s′ holds never matters (here: garbage onehot(0) on terminal rows).
  Dataset garbage = f.data;
  int terminals = 0;
  for (int64_t i = 0; i < garbage.num_transitions(); ++i) {
    if (!garbage.terminated[static_cast<std::size_t>(i)]) continue;
    garbage.next_observations.row(i).setZero();
    garbage.next_observations(i, 0) = 1.0f;
    ++terminals;
  }
  ASSERT_GT(terminals, 10);
  const LstdMuModel g = LstdMu(garbage, f.phi, nullptr, s).fit(pi);
  EXPECT_LT((g.xi() - m.xi()).cwiseAbs().maxCoeff(), 1e-9);

  // Treating those terminals as truncations (bootstrapping into state 0) changes μ(4, right).
  Dataset as_truncated = garbage;
  for (int64_t i = 0; i < as_truncated.num_transitions(); ++i) {
    if (!as_truncated.terminated[static_cast<std::size_t>(i)]) continue;
    as_truncated.terminated[static_cast<std::size_t>(i)] = 0;
    as_truncated.truncated[static_cast<std::size_t>(i)] = 1;
  }
  const LstdMuModel t = LstdMu(as_truncated, f.phi, nullptr, s).fit(pi);
  EXPECT_GT(std::abs(model_table(t, 5)(9, 0) - 0.0), 0.1);  // now visits state 0
}

// An expert that always goes right, from every state, with a time limit of 2: only (s, right)
// is ever seen, so A is singular without the ridge and the solver falls back to min-norm.
Dataset right_only(const Chain& c) {
  Dataset ds;
  ds.env_id = "Chain";
  ds.num_actions = 2;
  ds.observations.resize(0, c.n);
  ds.next_observations.resize(0, c.n);
  for (int s0 = 0; s0 < c.n; ++s0) {
    Episode ep;
    ep.observations = RowMatrixF::Zero(2, c.n);
    ep.next_observations = RowMatrixF::Zero(2, c.n);
    int s = s0, t = 0;
    for (; t < 2; ++t) {
      ep.observations(t, s) = 1.0f;
      ep.actions.push_back(1);
      ep.rewards.push_back(0.0);
      if (c.terminal(s, 1)) {
        ep.terminated = true;
        ++t;
        break;
      }
      s = c.next(s, 1);
      ep.next_observations(t, s) = 1.0f;
    }
    ep.truncated = !ep.terminated;
    ep.observations.conservativeResize(t, Eigen::NoChange);
    ep.next_observations.conservativeResize(t, Eigen::NoChange);
    ds.append_episode(ep);
  }
  return ds;
}

TEST(LstdMu, ExpertNextActionsRankDeficiencyFallbackAndBootstrappedExpertMu) {
  Chain c{5};
  Dataset data = right_only(c);
  auto phi = std::make_shared<TabularFeatures>(5, 2);
  ChainPolicy right(5, 1.0, 1.0);
  // Next actions from the data; truncated ends need a fallback.
  EXPECT_THROW(expert_next_action_probs(data, nullptr), Error);
  RowMatrixF p = expert_next_action_probs(data, &right);
  ASSERT_EQ(p.rows(), data.num_transitions());
  for (int64_t i = 0; i < data.num_transitions(); ++i) {
    if (data.terminated[static_cast<std::size_t>(i)]) {
      EXPECT_EQ(p.row(i).sum(), 0.0f);
    } else {
      EXPECT_EQ(p(i, 1), 1.0f);
      EXPECT_EQ(p(i, 0), 0.0f);
    }
  }
  LstdMuSettings s;
  s.gamma = 0.9;
  s.ridge = 0.0;
  LstdMuModel m = LstdMu(data, phi, nullptr, s).fit_next_probs(p);
  EXPECT_TRUE(m.info().fallback);
  EXPECT_EQ(m.info().rank, 5);
  const Eigen::MatrixXd exact = chain_exact_mu(c, right, 0.9);
  const Eigen::MatrixXd table = model_table(m, 5);
  for (int st = 0; st < 5; ++st) {
    EXPECT_LT((table.row(2 * st + 1) - exact.row(2 * st + 1)).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT(table.row(2 * st).cwiseAbs().maxCoeff(), 1e-12);  // never seen: left at 0
  }
  // With ε the system is regular and the seen rows stay close.
  s.ridge = 0.01;
  LstdMuModel r = LstdMu(data, phi, nullptr, s).fit_next_probs(p);
  EXPECT_FALSE(r.info().fallback);
  EXPECT_LT((model_table(r, 5).row(3) - exact.row(3)).cwiseAbs().maxCoeff(), 0.05);

  // μ_E with the LSTD tail equals the exact μ of (s0, right) averaged over the five starts.
  Eigen::VectorXd want = Eigen::VectorXd::Zero(10);
  for (int st = 0; st < 5; ++st) want += exact.row(2 * st + 1).transpose() / 5.0;
  EXPECT_LT((expert_feature_expectations(data, *phi, {0.9, ExpertMuMode::kEmpiricalBootstrapped},
                                         &m, &right) -
             want)
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
  // The plain empirical μ_E stops at the time limit and is short.
  const Eigen::VectorXd plain = expert_feature_expectations(data, *phi, {0.9});
  EXPECT_GT((plain - want).cwiseAbs().maxCoeff(), 0.1);
}

// Where the time index skips steps, the next stored action was not taken at s′: the fallback's.
TEST(LstdMu, ExpertNextActionsAcrossSkippedStepsComeFromTheFallback) {
  Dataset d;
  d.num_actions = 2;
  Episode ep;
  ep.observations = RowMatrixF::Zero(4, 5);
  ep.next_observations = RowMatrixF::Zero(4, 5);
  const int s[4] = {0, 1, 2, 3}, s2[4] = {1, 4, 3, 4};
  for (int i = 0; i < 4; ++i) {
    ep.observations(i, s[i]) = 1.0f;
    ep.next_observations(i, s2[i]) = 1.0f;
  }
  ep.actions = {0, 1, 1, 0};
  ep.rewards.assign(4, 0.0);
  ep.terminated = true;
  ep.time_steps = {0, 1, 5, 6};
  d.append_episode(ep);
  ChainPolicy fallback(5, 0.2, 0.6);
  // Terminated, so only the gap needs the fallback.
  EXPECT_THROW(expert_next_action_probs(d, nullptr), Error);
  const RowMatrixF p = expert_next_action_probs(d, &fallback);
  EXPECT_EQ(p(0, 1), 1.0f);  // t 0 → 1: the data's a_1
  EXPECT_EQ(p(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(p(1, 1), static_cast<float>(fallback.right(4)));  // t 1 → 5: π(·|s'_1 = 4)
  EXPECT_FLOAT_EQ(p(1, 0), static_cast<float>(1 - fallback.right(4)));
  EXPECT_EQ(p(2, 0), 1.0f);         // t 5 → 6: the data's a_3
  EXPECT_EQ(p.row(3).sum(), 0.0f);  // terminal
  // Without the index the same rows are consecutive: no fallback needed.
  d.time_index.clear();
  const RowMatrixF q = expert_next_action_probs(d, nullptr);
  EXPECT_EQ(q(1, 1), 1.0f);
}

TEST(LstdMu, EstimatorReadsOutOverTrainAndValidationStarts) {
  ChainFixture f;
  ChainPolicy pi(5, 0.2, 0.9);
  Dataset val = chain_dataset(f.chain, 30, 6, 99);
  LstdMuSettings s;
  s.gamma = 0.9;
  auto psi = std::make_shared<TabularFeatures>(5, 2);  // a separate (equal) ψ
  LstdMuEstimator est(f.data, val, f.phi, psi, s);
  EXPECT_THROW(est.last_model(), Error);
  EXPECT_EQ(est.initial_observations().rows(), f.data.num_episodes() + val.num_episodes());
  const Eigen::VectorXd mu = est.estimate(pi);
  EXPECT_LT(
      (mu - est.last_model().mu_of_policy(est.initial_observations(), pi)).cwiseAbs().maxCoeff(),
      1e-12);
  // (1−γ)μ of tabular features is a sub-probability occupancy (the chain can terminate).
  EXPECT_GT((1 - s.gamma) * mu.sum(), 0.1);
  EXPECT_LE((1 - s.gamma) * mu.sum(), 1.0 + 1e-3);
}

TEST(LstdMu, BadInputGetsErrors) {
  ChainFixture f;
  ChainPolicy pi(5, 0.2, 0.9);
  LstdMuSettings bad;
  bad.gamma = 1.0;
  EXPECT_THROW(LstdMu(f.data, f.phi, nullptr, bad), Error);
  bad = {};
  bad.ridge = -1;
  EXPECT_THROW(LstdMu(f.data, f.phi, nullptr, bad), Error);
  bad = {};
  bad.chunk_rows = 0;
  EXPECT_THROW(LstdMu(f.data, f.phi, nullptr, bad), Error);
  EXPECT_THROW(LstdMu(f.data.empty_like(), f.phi, nullptr), Error);
  EXPECT_THROW(LstdMu(f.data, nullptr, nullptr), Error);
  EXPECT_THROW(LstdMu(f.data, std::make_shared<TabularFeatures>(4, 2), nullptr), Error);
  EXPECT_THROW(LstdMu(f.data, f.phi, std::make_shared<TabularFeatures>(5, 3)), Error);
  Dataset cont = f.data;
  cont.action_kind = ActionKind::kContinuous;
  EXPECT_THROW(LstdMu(cont, f.phi, nullptr), Error);

  LstdMu lstd(f.data, f.phi);
  EXPECT_THROW(lstd.fit(ChainPolicy(4, 0.1, 0.2)), Error);
  RowMatrixF probs = RowMatrixF::Constant(f.data.num_transitions(), 2, 0.5f);
  EXPECT_NO_THROW(lstd.fit_next_probs(probs));
  EXPECT_THROW(lstd.fit_next_probs(probs.topRows(3)), Error);
  probs(0, 0) = 0.9f;  // row sums to 1.4
  if (!f.data.terminated[0]) {
    try {
      lstd.fit_next_probs(probs);
      ADD_FAILURE() << "no error for a row that is not a distribution";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("row 0"), std::string::npos) << e.what();
    }
  }
  probs(0, 0) = -0.5f;
  probs(0, 1) = 1.5f;
  if (!f.data.terminated[0]) {
    EXPECT_THROW(lstd.fit_next_probs(probs), Error);
  }
  // A model needs a basis whose size matches ξ.
  EXPECT_THROW(LstdMuModel(f.phi, Eigen::MatrixXd::Zero(3, 3), 0.9, {}), Error);
  EXPECT_THROW(LstdMuModel(nullptr, Eigen::MatrixXd::Zero(10, 10), 0.9, {}), Error);
}

}  // namespace
}  // namespace batchirl::irl
