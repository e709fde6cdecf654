// Offline IQ-Learn: the objective's gradient, a hand-built chain whose answer is known, CartPole-v1
// from the committed expert, determinism, model files and bad settings.
#include "batchirl/il/iq_learn.h"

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
#include "batchirl/nn/gradient_penalty.h"
#include "batchirl/rl/rollout.h"

namespace batchirl::il {
namespace {

using MatD = nn::RowMatrix<double>;

MatD random_matrix(Pcg64& rng, Eigen::Index rows, Eigen::Index cols) {
  MatD m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.normal();
  return m;
}

// dL/dθ of every objective variant against central differences, in double.
TEST(IqLearnObjective, GradientMatchesFiniteDifferences) {
  for (IqDivergence div : {IqDivergence::kChi2, IqDivergence::kTotalVariation})
    for (IqValueLoss value : {IqValueLoss::kValueExpert, IqValueLoss::kV0})
      for (bool with_target : {false, true})
        for (double temperature : {0.5, 0.05}) {
          const std::string what = enum_name(div) + "/" + enum_name(value) +
                                   (with_target ? "/target" : "") + "/α " +
                                   std::to_string(temperature);
          IqLearnSettings s;
          s.hidden = {5, 4};
          s.divergence = div;
          s.value_loss = value;
          s.temperature = temperature;
          s.chi2_alpha = 0.7;
          s.gamma = 0.9;
          nn::Network<double> net(iq_learn_architecture(s, 3, 3), 11);
          nn::Network<double> target(iq_learn_architecture(s, 3, 3), 12);
          Pcg64 rng(5);
          const MatD x = random_matrix(rng, 6, 3), next = random_matrix(rng, 6, 3),
                     starts = random_matrix(rng, 2, 3);
          const std::vector<int> actions = {0, 1, 2, 1, 0, 2};
          const std::vector<double> not_done = {1, 1, 0, 1, 0, 1};  // two terminal transitions
          IqObjective<double> obj(s);
          auto loss = [&] {
            return obj
                .evaluate(net, x, actions, next, not_done, starts, with_target ? &target : nullptr,
                          false)
                .total;
          };
          net.zero_grad();
          const auto terms = obj.evaluate(net, x, actions, next, not_done, starts,
                                          with_target ? &target : nullptr, true);
          EXPECT_NEAR(terms.total, terms.softq + terms.value + terms.chi2, 1e-12) << what;
          EXPECT_EQ(terms.chi2 == 0.0, div == IqDivergence::kTotalVariation) << what;
          const nn::Vector<double> grads = net.grads();
          nn::testing::expect_gradient(loss, net.params().data(), grads.data(), net.num_params(),
                                       what);
        }
}

// With value_expert the χ² objective is E[V(s) − Q(s,a)] + E[r²]/(4·chi2_alpha) ≥ 0: V − Q(s,a) =
// −α·log π(a|s). Checks the terms against that closed form on one batch.
TEST(IqLearnObjective, ValueExpertTermsMatchTheirClosedForm) {
  IqLearnSettings s;
  s.temperature = 0.3;
  nn::Network<double> net(iq_learn_architecture(s, 2, 2), 3);
  Pcg64 rng(9);
  const MatD x = random_matrix(rng, 4, 2), next = random_matrix(rng, 4, 2);
  const std::vector<int> actions = {0, 1, 1, 0};
  const std::vector<double> not_done = {1, 0, 1, 1};
  IqObjective<double> obj(s);
  const auto t = obj.evaluate(net, x, actions, next, not_done, MatD(0, 2), nullptr, false);
  const MatD q = net.predict(0, x), qn = net.predict(0, next);
  auto soft_v = [&](const MatD& m, int b) {
    return s.temperature *
           std::log(std::exp(m(b, 0) / s.temperature) + std::exp(m(b, 1) / s.temperature));
  };
  double neg_log_pi = 0, r2 = 0;
  for (int b = 0; b < 4; ++b) {
    neg_log_pi += (soft_v(q, b) - q(b, actions[b])) / 4;
    const double r = q(b, actions[b]) - not_done[b] * s.gamma * soft_v(qn, b);
    r2 += r * r / 4;
  }
  EXPECT_NEAR(t.softq + t.value, neg_log_pi, 1e-9);
  EXPECT_NEAR(t.chi2, r2 / (4 * s.chi2_alpha), 1e-9);
  EXPECT_GE(t.total, 0.0);
}

using fixtures::chain_demos;

IqLearnSettings chain_settings() {
  IqLearnSettings s;
  s.steps = 2000;
  s.eval_every = 500;
  s.adam.lr = 1e-3;
  return s;
}

TEST(IqLearnChain, LearnsTheExpertsActionAndItsRewardRanksItFirst) {
  const Dataset d = chain_demos(9);
  const Split split = split_episodes(d, {0.7, 1});
  const IqLearnModel m = train_iq_learn(split, chain_settings(), 4);
  RowMatrixF states = RowMatrixF::Identity(4, 4).topRows(3);
  const RowMatrixF probs = m.policy_probabilities(states);
  const RowMatrixF next = RowMatrixF::Identity(4, 4).bottomRows(3);
  const std::vector<uint8_t> terminated = {0, 0, 1};
  const std::vector<int32_t> right = {1, 1, 1}, left = {0, 0, 0};
  const std::vector<double> r_right = m.rewards(states, right, next, terminated);
  const std::vector<double> r_left = m.rewards(states, left, next, terminated);
  for (int s = 0; s < 3; ++s) {
    EXPECT_GT(probs(s, 1), 0.99f) << "state " << s;
    EXPECT_GT(r_right[s], r_left[s] + 0.05) << "state " << s;
    // At the optimum the χ² term drives the expert's reward to 0 (the first two terms are
    // E[−α·log π(a|s)], already ~0 once π is sure), so Q(s, a_E) = γ·V(s′): the soft Bellman
    // equation with r = 0 on the expert's transitions.
    EXPECT_NEAR(r_right[s], 0.0, 0.01) << "state " << s;
  }
  // The greedy policy of the model file's kind takes it too.
  RowMatrixF greedy;
  m.greedy_policy()->probabilities(states, greedy);
  for (int s = 0; s < 3; ++s) EXPECT_EQ(greedy(s, 1), 1.0f);
  // V and π agree with Q: V = α·log Σ exp(Q/α) ≥ max Q, π = softmax(Q/α).
  const RowMatrixF q = m.q_values(states);
  const Eigen::VectorXd v = m.values(states);
  for (int s = 0; s < 3; ++s) {
    EXPECT_GE(v[s] + 1e-4, q.row(s).maxCoeff());
    EXPECT_NEAR(probs(s, 1), 1 / (1 + std::exp((q(s, 0) - q(s, 1)) / m.settings.temperature)),
                1e-4);
  }
  // rewards(Dataset) is the per-transition form of the same.
  const std::vector<double> all = m.rewards(d);
  EXPECT_EQ(all.size(), static_cast<std::size_t>(d.num_transitions()));
  EXPECT_EQ(m.history.steps.back(), 2000);
  EXPECT_GT(m.history.val_top1.back(), 0.99);
}

// W1 (TV with the gradient penalty): the expert's action is still learned, and Q(·, a) is held
// near 1-Lipschitz in the state on the data (the penalty's value there, measured after training,
// is far below TV's without it, where nothing bounds Q's slope).
TEST(IqLearnChain, W1HoldsQNearOneLipschitzAndLearnsTheExpertsAction) {
  const Split split = split_episodes(chain_demos(9), {0.7, 1});
  IqLearnSettings tv = chain_settings();
  tv.divergence = IqDivergence::kTotalVariation;
  IqLearnSettings w1 = tv;
  w1.gradient_penalty = 10;
  const IqLearnModel with = train_iq_learn(split, w1, 4), without = train_iq_learn(split, tv, 4);
  const RowMatrixF states = RowMatrixF::Identity(4, 4).topRows(3);
  RowMatrixF greedy;
  with.greedy_policy()->probabilities(states, greedy);
  for (int st = 0; st < 3; ++st) EXPECT_EQ(greedy(st, 1), 1.0f) << "state " << st;
  auto penalty_on_data = [&](const IqLearnModel& m) {
    nn::Network<float> net = m.network;
    nn::GradientPenalty<float> gp;
    return gp.evaluate(
        net, 0, normalised_observations(m.normalizer, split.train.observations, m.obs_dim, "test"),
        1.0, false);
  };
  const double p_with = penalty_on_data(with), p_without = penalty_on_data(without);
  EXPECT_LT(p_with, 0.1) << "without the penalty: " << p_without;
  EXPECT_GT(p_without, 10 * p_with);
}

TEST(IqLearnChain, TerminalTransitionsDoNotBootstrapAndTruncatedOnesDo) {
  const Dataset d = chain_demos(3);
  const IqLearnModel m = train_iq_learn(split_episodes(d, {0.7, 1}), chain_settings(), 4);
  RowMatrixF s = RowMatrixF::Identity(4, 4).row(2), n = RowMatrixF::Identity(4, 4).row(3);
  const std::vector<int32_t> a = {1};
  const std::vector<uint8_t> term = {1}, trunc = {0};
  const double q = m.q_values(s)(0, 1);
  EXPECT_DOUBLE_EQ(m.rewards(s, a, n, term)[0], static_cast<double>(q));
  EXPECT_NEAR(m.rewards(s, a, n, trunc)[0], q - m.settings.gamma * m.values(n)[0], 1e-5);
}

TEST(IqLearnChain, SameSeedSameNetworkOtherSeedOther) {
  const Split split = split_episodes(chain_demos(6), {0.7, 1});
  IqLearnSettings s = chain_settings();
  s.steps = 300;
  for (IqValueLoss value : {IqValueLoss::kValueExpert, IqValueLoss::kV0}) {
    s.value_loss = value;
    const IqLearnModel a = train_iq_learn(split, s, 8), b = train_iq_learn(split, s, 8),
                       c = train_iq_learn(split, s, 9);
    EXPECT_TRUE(a.network.params() == b.network.params());
    EXPECT_EQ(a.history.val_loss, b.history.val_loss);
    EXPECT_FALSE(a.network.params() == c.network.params());
  }
}

// Online selection (train_q_network, shared by the Q-network learners): the best-rated checkpoint
// is returned, ties to the later one, and the record survives the model file.
TEST(IqLearnChain, OnlineSelectionReturnsTheBestRatedCheckpointTiesToTheLater) {
  batchirl::testing::TempDir dir;
  const Split split = split_episodes(chain_demos(6), {0.7, 1});
  IqLearnSettings s = chain_settings();
  s.steps = 500;
  const std::vector<double> scores = {1, 3, 3, 2, 0};  // at steps 100 .. 500
  std::size_t call = 0;
  QSelection sel{100, [&](const nn::Network<float>&, const nn::Normalizer&) {
                   return QSelectionScore{scores.at(call++), 7};
                 }};
  const IqLearnModel m = train_iq_learn(split, s, 4, {}, sel);
  EXPECT_EQ(call, 5u);
  EXPECT_EQ(m.history.selection.steps, (std::vector<int64_t>{100, 200, 300, 400, 500}));
  EXPECT_EQ(m.history.selection.selected_step, 300);
  EXPECT_EQ(m.history.selection.env_steps, 35);
  s.steps = 300;
  const IqLearnModel at300 = train_iq_learn(split, s, 4);
  EXPECT_TRUE(m.network.params() == at300.network.params());
  EXPECT_FALSE(at300.history.selected());
  save_iq_learn(dir / "iq.h5", m);
  const IqLearnModel back = load_iq_learn(dir / "iq.h5");
  EXPECT_EQ(back.history.selection.scores, scores);
  EXPECT_EQ(back.history.selection.selected_step, 300);
  EXPECT_EQ(back.history.selection.env_steps, 35);
}

TEST(IqLearnModelFile, RoundTripsAndLoadsAsAGreedyQPolicy) {
  batchirl::testing::TempDir dir;
  IqLearnSettings s = chain_settings();
  s.steps = 200;
  s.divergence = IqDivergence::kTotalVariation;
  const IqLearnModel m = train_iq_learn(split_episodes(chain_demos(6), {0.7, 1}), s, 2);
  const std::filesystem::path p = dir / "iq.h5";
  save_iq_learn(p, m);
  const IqLearnModel back = load_iq_learn(p);
  EXPECT_TRUE(back.network.params() == m.network.params());
  EXPECT_EQ(back.settings.divergence, IqDivergence::kTotalVariation);
  EXPECT_EQ(back.history.steps, m.history.steps);
  EXPECT_TRUE(std::isnan(back.history.train_loss.front()));
  const RowMatrixF states = RowMatrixF::Identity(4, 4);
  const auto policy = load_policy_file(p);
  RowMatrixF scores;
  policy->action_scores(states, scores);
  EXPECT_TRUE(scores == m.q_values(states));
}

TEST(IqLearnSettingsTest, BadValuesAreOneLineErrorsNamingTheKey) {
  auto error_of = [](const nlohmann::json& j) -> std::string {
    try {
      settings_from_json<IqLearnSettings>(j, "run.toml: iq_learn");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of({{"temperature", 0.0}}), "run.toml: iq_learn.temperature: must be > 0, got 0");
  EXPECT_EQ(error_of({{"chi2_alpha", -1.0}}), "run.toml: iq_learn.chi2_alpha: must be > 0, got -1");
  EXPECT_NE(error_of({{"divergence", "kl"}}).find("iq_learn.divergence: unknown value 'kl'"),
            std::string::npos)
      << error_of({{"divergence", "kl"}});
  EXPECT_NE(error_of({{"value_loss", "value"}}).find("iq_learn.value_loss: unknown value"),
            std::string::npos);
  EXPECT_NE(error_of({{"gama", 0.9}}).find("unknown key 'gama'"), std::string::npos);
  // train_iq_learn checks its settings too, and refuses continuous actions.
  Split split = split_episodes(chain_demos(3), {0.7, 1});
  IqLearnSettings bad;
  bad.temperature = -1;
  EXPECT_THROW(train_iq_learn(split, bad, 0), Error);
  split.train.action_kind = ActionKind::kContinuous;
  EXPECT_THROW(train_iq_learn(split, IqLearnSettings{}, 0), Error);
}

// CartPole-v1 from the committed expert (CartPole-v0's Q-network, greedy): 3 demonstration
// episodes, 20 000 steps with run_offline.sh's CartPole temperature 0.001. The greedy policy's
// simulator return must be near the expert's on the same start states.
TEST(IqLearnCartPole, GreedyPolicyReturnIsNearTheExperts) {
  IqLearnSettings s;
  s.temperature = 0.001;
  s.steps = 20000;
  const IqLearnModel m = train_iq_learn(fixtures::cartpole_expert_split(), s, 0);
  fixtures::expect_near_cartpole_expert(*m.greedy_policy());
  EXPECT_GT(m.history.val_top1.back(), 0.8);
}

}  // namespace
}  // namespace batchirl::il
