// RCAL: the objective's subgradient and closed form, a hand-built chain whose answer is known (the
// margin and the sparse reward), CartPole-v1 from the committed expert, determinism, model files
// and bad settings.
#include "batchirl/il/rcal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/data/test_util.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/il/test_util.h"
#include "batchirl/methods/method.h"
#include "batchirl/nn/gradcheck.h"
#include "batchirl/rl/rollout.h"

namespace batchirl::il {
namespace {

using MatD = nn::RowMatrix<double>;
using fixtures::chain_demos;

MatD gaussian_matrix(Pcg64& rng, Eigen::Index rows, Eigen::Index cols) {
  MatD m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.normal();
  return m;
}

TEST(RcalObjective, SubgradientMatchesFiniteDifferences) {
  for (double lambda : {0.0, 0.3, 2.0}) {
    RcalSettings s;
    s.hidden = {5, 4};
    s.lambda = lambda;
    s.margin = 0.7;
    s.gamma = 0.9;
    nn::Network<double> net(rcal_architecture(s, 3, 3), 11);
    Pcg64 rng(5);
    const MatD x = gaussian_matrix(rng, 6, 3), next = gaussian_matrix(rng, 6, 3);
    const std::vector<int> actions = {0, 1, 2, 1, 0, 2};
    const std::vector<double> not_done = {1, 1, 0, 1, 0, 1};  // two terminal transitions
    RcalObjective<double> obj(s);
    auto loss = [&] { return obj.evaluate(net, x, actions, next, not_done, false).total; };
    net.zero_grad();
    const auto t = obj.evaluate(net, x, actions, next, not_done, true);
    EXPECT_NEAR(t.total, t.margin + lambda * t.reward_l1, 1e-12);
    const nn::Vector<double> grads = net.grads();
    nn::testing::expect_gradient(loss, net.params().data(), grads.data(), net.num_params(),
                                 "lambda " + std::to_string(lambda));
  }
}

// The two terms against their definitions, computed from the network's outputs by hand.
TEST(RcalObjective, TermsMatchTheirDefinitions) {
  RcalSettings s;
  s.margin = 0.5;
  s.lambda = 0.4;
  nn::Network<double> net(rcal_architecture(s, 2, 3), 3);
  Pcg64 rng(9);
  const MatD x = gaussian_matrix(rng, 4, 2), next = gaussian_matrix(rng, 4, 2);
  const std::vector<int> actions = {0, 2, 1, 0};
  const std::vector<double> not_done = {1, 0, 1, 1};
  RcalObjective<double> obj(s);
  const auto t = obj.evaluate(net, x, actions, next, not_done, false);
  const MatD q = net.predict(0, x), qn = net.predict(0, next);
  double margin = 0, l1 = 0;
  for (int b = 0; b < 4; ++b) {
    double best = -INFINITY;
    for (int c = 0; c < 3; ++c) best = std::max(best, q(b, c) + (c == actions[b] ? 0 : s.margin));
    margin += (best - q(b, actions[b])) / 4;
    l1 += std::abs(q(b, actions[b]) - not_done[b] * s.gamma * qn.row(b).maxCoeff()) / 4;
  }
  EXPECT_NEAR(t.margin, margin, 1e-12);
  EXPECT_NEAR(t.reward_l1, l1, 1e-12);
  EXPECT_GE(t.margin, 0.0);  // the hinge is never negative: the expert's own action adds 0
}

RcalSettings rcal_chain_settings(double lambda) {
  RcalSettings s;
  s.steps = 3000;
  s.eval_every = 1000;
  s.lambda = lambda;
  return s;
}

// On the chain the expert always goes right. The large margin alone separates the actions by the
// margin; the reward term then makes the implied reward R(s, right) = Q(s,1) − γ·max Q(s′) ≈ 0 on
// the expert's transitions (sparse), which without it is free, while the margin still holds.
TEST(RcalChain, LearnsTheMarginAndTheRewardTermMakesTheExpertsRewardSparse) {
  const Dataset d = chain_demos(9);
  const Split split = split_episodes(d, {0.7, 1});
  const RowMatrixF states = RowMatrixF::Identity(4, 4).topRows(3);
  const RowMatrixF next = RowMatrixF::Identity(4, 4).bottomRows(3);
  const std::vector<uint8_t> terminated = {0, 0, 1};
  const std::vector<int32_t> right = {1, 1, 1};
  double l1_without = 0, l1_with = 0;
  for (double lambda : {0.0, 1.0}) {
    const RcalModel m = train_rcal(split, rcal_chain_settings(lambda), 4);
    const RowMatrixF q = m.q_values(states);
    const std::vector<double> r = m.rewards(states, right, next, terminated);
    for (int s = 0; s < 3; ++s) {
      EXPECT_GT(q(s, 1) - q(s, 0), 0.95 * m.settings.margin) << "λ " << lambda << ", state " << s;
      (lambda == 0 ? l1_without : l1_with) += std::abs(r[s]) / 3;
    }
    RowMatrixF greedy;
    m.greedy_policy()->probabilities(states, greedy);
    for (int s = 0; s < 3; ++s) EXPECT_EQ(greedy(s, 1), 1.0f);
    EXPECT_GT(m.history.val_top1.back(), 0.99);
    EXPECT_EQ(m.history.steps.back(), 3000);
  }
  EXPECT_LT(l1_with, 0.1) << "without " << l1_without;  // Adam on an L1 term hovers near 0
  EXPECT_GT(l1_without, 8 * l1_with);
}

TEST(RcalChain, TerminalTransitionsDoNotBootstrapAndTruncatedOnesDo) {
  const RcalModel m =
      train_rcal(split_episodes(chain_demos(3), {0.7, 1}), rcal_chain_settings(0.1), 4);
  const RowMatrixF s = RowMatrixF::Identity(4, 4).row(2), n = RowMatrixF::Identity(4, 4).row(3);
  const std::vector<int32_t> a = {1};
  const std::vector<uint8_t> term = {1}, trunc = {0};
  const double q = m.q_values(s)(0, 1);
  EXPECT_DOUBLE_EQ(m.rewards(s, a, n, term)[0], q);
  EXPECT_NEAR(m.rewards(s, a, n, trunc)[0], q - m.settings.gamma * m.q_values(n).maxCoeff(), 1e-6);
  const std::vector<double> all = m.rewards(chain_demos(3));
  EXPECT_EQ(all.size(), 6u);
}

TEST(RcalChain, SameSeedSameNetworkOtherSeedOther) {
  const Split split = split_episodes(chain_demos(6), {0.7, 1});
  RcalSettings s = rcal_chain_settings(0.1);
  s.steps = 300;
  const RcalModel a = train_rcal(split, s, 8), b = train_rcal(split, s, 8),
                  c = train_rcal(split, s, 9);
  EXPECT_TRUE(a.network.params() == b.network.params());
  EXPECT_EQ(a.history.val_loss, b.history.val_loss);
  EXPECT_FALSE(a.network.params() == c.network.params());
  s.normalize = false;  // raw observations: identity normaliser, another network
  const RcalModel raw = train_rcal(split, s, 8);
  EXPECT_TRUE(raw.normalizer.mean.isZero());
  EXPECT_FALSE(raw.network.params() == a.network.params());
}

TEST(RcalModelFile, RoundTripsAndLoadsAsAGreedyQPolicy) {
  batchirl::testing::TempDir dir;
  RcalSettings s = rcal_chain_settings(0.2);
  s.steps = 200;
  s.margin = 0.8;
  const RcalModel m = train_rcal(split_episodes(chain_demos(6), {0.7, 1}), s, 2);
  const std::filesystem::path p = dir / "rcal.h5";
  save_rcal(p, m);
  const RcalModel back = load_rcal(p);
  EXPECT_TRUE(back.network.params() == m.network.params());
  EXPECT_EQ(back.settings.margin, 0.8);
  EXPECT_EQ(back.history.steps, m.history.steps);
  EXPECT_TRUE(std::isnan(back.history.train_loss.front()));
  const RowMatrixF states = RowMatrixF::Identity(4, 4);
  RowMatrixF scores;
  load_policy_file(p)->action_scores(states, scores);
  EXPECT_TRUE(scores == m.q_values(states));
  // Another method's Q-network file is not an RCAL model.
  EXPECT_THROW(
      {
        try {
          load_rcal(BATCHIRL_TEST_DATA "/../../models/experts/CartPole-v0/model.h5");
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("kind: not \"rcal\""), std::string::npos)
              << e.what();
          throw;
        }
      },
      Error);
}

TEST(RcalSettingsTest, BadValuesAreOneLineErrorsNamingTheKey) {
  auto error_of = [](const nlohmann::json& j) -> std::string {
    try {
      settings_from_json<RcalSettings>(j, "run.toml: rcal");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of({{"lambda", -1.0}}), "run.toml: rcal.lambda: must be >= 0, got -1");
  EXPECT_EQ(error_of({{"margin", -0.5}}), "run.toml: rcal.margin: must be >= 0, got -0.5");
  EXPECT_EQ(error_of({{"gamma", 1.0}}), "run.toml: rcal.gamma: must be in [0, 1), got 1");
  EXPECT_EQ(error_of({{"hidden", std::vector<int>{}}}),
            "run.toml: rcal.hidden: needs at least one layer");
  EXPECT_NE(error_of({{"lamda", 0.9}}).find("unknown key 'lamda'"), std::string::npos);
  Split split = split_episodes(chain_demos(3), {0.7, 1});
  RcalSettings bad;
  bad.steps = -1;
  EXPECT_THROW(train_rcal(split, bad, 0), Error);
  split.train.action_kind = ActionKind::kContinuous;
  EXPECT_THROW(train_rcal(split, RcalSettings{}, 0), Error);
  split = split_episodes(chain_demos(3), {0.7, 1});
  split.train.next_observations.resize(0, 4);
  try {
    train_rcal(split, RcalSettings{}, 0);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "rcal (its train split) needs next observations (s'); the dataset has none (an "
                 "(s, a)-only dataset)");
  }
}

// CartPole-v1 from the committed expert (CartPole-v0's Q-network, greedy): 3 demonstration
// episodes and the defaults. The greedy policy's return must be near the expert's on the same
// start states.
TEST(RcalCartPole, GreedyPolicyReturnIsNearTheExperts) {
  const RcalModel m = train_rcal(fixtures::cartpole_expert_split(), RcalSettings{}, 0);
  fixtures::expect_near_cartpole_expert(*m.greedy_policy());
  EXPECT_GT(m.history.val_top1.back(), 0.8);
}

}  // namespace
}  // namespace batchirl::il
