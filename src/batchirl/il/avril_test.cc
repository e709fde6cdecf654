// AVRIL: the negative ELBO's gradient (both networks) and closed form, a hand-built chain (the
// expert's action, and the posterior mean at its stationary point given the TD error), CartPole-v1
// from the committed expert, determinism, model files and bad settings.
#include "batchirl/il/avril.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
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

MatD normal_matrix(Pcg64& rng, Eigen::Index rows, Eigen::Index cols) {
  MatD m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.normal();
  return m;
}

TEST(AvrilObjective, GradientOfBothNetworksMatchesFiniteDifferences) {
  for (bool state_only : {true, false})
    for (double lambda : {1.0, 0.3}) {
      const std::string what =
          std::string(state_only ? "state-only" : "state-action") + " λ " + std::to_string(lambda);
      AvrilSettings s;
      s.hidden = {5, 4};
      s.encoder_hidden = {4};
      s.state_only = state_only;
      s.lambda = lambda;
      s.gamma = 0.9;
      nn::Network<double> q(avril_q_architecture(s, 3, 3), 11);
      nn::Network<double> e(avril_encoder_architecture(s, 3, 3), 12);
      Pcg64 rng(5);
      const MatD x = normal_matrix(rng, 6, 3), next = normal_matrix(rng, 6, 3);
      const std::vector<int> actions = {0, 1, 2, 1, 0, 2};
      const std::vector<double> not_done = {1, 1, 0, 1, 0, 1};
      AvrilObjective<double> obj(s);
      auto loss = [&] { return obj.evaluate(q, e, x, actions, next, not_done, false).total; };
      q.zero_grad();
      e.zero_grad();
      const auto t = obj.evaluate(q, e, x, actions, next, not_done, true);
      EXPECT_NEAR(t.total, t.nll + t.kl + lambda * t.td_nll, 1e-12) << what;
      const nn::Vector<double> gq = q.grads(), ge = e.grads();
      nn::testing::expect_gradient(loss, q.params().data(), gq.data(), q.num_params(), what + " q");
      nn::testing::expect_gradient(loss, e.params().data(), ge.data(), e.num_params(),
                                   what + " encoder");
    }
}

// The three terms against their definitions, computed from the networks' outputs by hand.
TEST(AvrilObjective, TermsMatchTheirDefinitions) {
  AvrilSettings s;
  nn::Network<double> q(avril_q_architecture(s, 2, 2), 3);
  nn::Network<double> e(avril_encoder_architecture(s, 2, 2), 4);
  Pcg64 rng(9);
  const MatD x = normal_matrix(rng, 3, 2), next = normal_matrix(rng, 3, 2);
  const std::vector<int> actions = {0, 1, 1};
  const std::vector<double> not_done = {1, 0, 1};
  AvrilObjective<double> obj(s);
  const auto t = obj.evaluate(q, e, x, actions, next, not_done, false);
  const MatD qs = q.predict(0, x), qn = q.predict(0, next), enc = e.predict(0, x);
  double nll = 0, kl = 0, td_nll = 0;
  for (int b = 0; b < 3; ++b) {
    const double lse = std::log(std::exp(qs(b, 0)) + std::exp(qs(b, 1)));
    nll += (lse - qs(b, actions[b])) / 3;
    const double p0 = 1 / (1 + std::exp(qn(b, 1) - qn(b, 0)));
    const double v_next = p0 * qn(b, 0) + (1 - p0) * qn(b, 1);
    const double td = qs(b, actions[b]) - not_done[b] * s.gamma * v_next;
    const double mu = enc(b, 0), sd = std::exp(enc(b, 1));
    kl += 0.5 * (-std::log(sd * sd) - 1 + sd * sd + mu * mu) / 3;
    td_nll += -(-0.5 * std::log(2 * std::numbers::pi) - std::log(sd) -
                0.5 * (td - mu) * (td - mu) / (sd * sd)) /
              3;
  }
  EXPECT_NEAR(t.nll, nll, 1e-12);
  EXPECT_NEAR(t.kl, kl, 1e-12);
  EXPECT_NEAR(t.td_nll, td_nll, 1e-12);
}

AvrilSettings avril_chain_settings(double lambda) {
  AvrilSettings s;
  s.steps = 3000;
  s.eval_every = 1000;
  s.adam.lr = 1e-3;
  s.lambda = lambda;
  return s;
}

// On the chain the expert always goes right. The policy learns it; with λ = 0 the posterior is
// the prior N(0, 1); with λ = 1 its mean sits at its stationary point given the TD error δ of Q,
// μ = λ·δ / (σ² + λ) (∂/∂μ of KL + λ·NLL(δ) = 0).
TEST(AvrilChain, LearnsTheExpertsActionAndThePosteriorFollowsTheTdError) {
  const Dataset d = chain_demos(9);
  const Split split = split_episodes(d, {0.7, 1});
  const RowMatrixF states = RowMatrixF::Identity(4, 4).topRows(3);
  const RowMatrixF next = RowMatrixF::Identity(4, 4).bottomRows(3);
  const std::vector<int32_t> right = {1, 1, 1};
  for (double lambda : {0.0, 1.0}) {
    const AvrilModel m = train_avril(split, avril_chain_settings(lambda), 4);
    RowMatrixF greedy;
    m.greedy_policy()->probabilities(states, greedy);
    for (int s = 0; s < 3; ++s) EXPECT_EQ(greedy(s, 1), 1.0f) << "λ " << lambda;
    EXPECT_GT(m.history.val_top1.back(), 0.99);
    const RowMatrixF q = m.q_values(states), qn = m.q_values(next);
    const RowMatrixF enc =
        m.encoder.predict(0, normalised_observations(m.normalizer, states, 4, "test"));
    const std::vector<double> mu = m.reward_means(states, right);
    for (int s = 0; s < 3; ++s) {
      EXPECT_DOUBLE_EQ(mu[s], enc(s, 0));
      const double var = std::exp(2.0 * enc(s, 1));
      if (lambda == 0) {
        EXPECT_NEAR(mu[s], 0.0, 0.05) << "state " << s;
        EXPECT_NEAR(var, 1.0, 0.1) << "state " << s;
        continue;
      }
      const double p0 = 1 / (1 + std::exp(qn(s, 1) - qn(s, 0)));
      const double v_next = p0 * qn(s, 0) + (1 - p0) * qn(s, 1);
      const double td = q(s, 1) - (s == 2 ? 0.0 : m.settings.gamma * v_next);  // 2 → goal ends
      EXPECT_NEAR(mu[s], lambda * td / (var + lambda), 0.05) << "state " << s << ", δ " << td;
    }
  }
}

TEST(AvrilChain, SameSeedSameNetworksAndTheFilesRoundTrip) {
  batchirl::testing::TempDir dir;
  const Split split = split_episodes(chain_demos(6), {0.7, 1});
  AvrilSettings s = avril_chain_settings(1.0);
  s.steps = 300;
  s.state_only = false;
  const AvrilModel a = train_avril(split, s, 8), b = train_avril(split, s, 8),
                   c = train_avril(split, s, 9);
  EXPECT_TRUE(a.network.params() == b.network.params());
  EXPECT_TRUE(a.encoder.params() == b.encoder.params());
  EXPECT_FALSE(a.network.params() == c.network.params());
  save_avril(dir / "q.h5", dir / "r.h5", a);
  const AvrilModel back = load_avril(dir / "q.h5", dir / "r.h5");
  EXPECT_TRUE(back.network.params() == a.network.params());
  EXPECT_TRUE(back.encoder.params() == a.encoder.params());
  EXPECT_FALSE(back.settings.state_only);
  EXPECT_EQ(back.history.steps, a.history.steps);
  const RowMatrixF states = RowMatrixF::Identity(4, 4);
  const std::vector<int32_t> acts = {0, 1, 1, 0};
  EXPECT_EQ(back.reward_means(states, acts), a.reward_means(states, acts));
  RowMatrixF scores;
  load_policy_file(dir / "q.h5")->action_scores(states, scores);
  EXPECT_TRUE(scores == a.q_values(states));
  // The encoder must be the Q-network's: another model's file is refused, naming it.
  save_avril(dir / "q2.h5", dir / "r2.h5",
             train_avril(split_episodes(chain_demos(6), {0.7, 1}), avril_chain_settings(1.0), 1));
  try {
    load_avril(dir / "q.h5", dir / "r2.h5");  // state-action Q-network, state-only encoder
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("r2.h5: architecture: not"), std::string::npos)
        << e.what();
  }
}

TEST(AvrilSettingsTest, BadValuesAreOneLineErrorsNamingTheKey) {
  auto error_of = [](const nlohmann::json& j) -> std::string {
    try {
      settings_from_json<AvrilSettings>(j, "run.toml: avril");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of({{"lambda", -1.0}}), "run.toml: avril.lambda: must be >= 0, got -1");
  EXPECT_EQ(error_of({{"encoder_hidden", std::vector<int>{}}}),
            "run.toml: avril.encoder_hidden: needs at least one layer");
  EXPECT_EQ(error_of({{"batch_size", 0}}), "run.toml: avril.batch_size: must be > 0, got 0");
  EXPECT_NE(error_of({{"lamda", 1}}).find("unknown key 'lamda'"), std::string::npos);
  Split split = split_episodes(chain_demos(3), {0.7, 1});
  split.train.action_kind = ActionKind::kContinuous;
  EXPECT_THROW(train_avril(split, AvrilSettings{}, 0), Error);
}

// CartPole-v1 from the committed expert (CartPole-v0's Q-network, greedy): 3 demonstration
// episodes and the defaults. The greedy policy's return must be near the expert's.
TEST(AvrilCartPole, GreedyPolicyReturnIsNearTheExperts) {
  const AvrilModel m = train_avril(fixtures::cartpole_expert_split(), AvrilSettings{}, 0);
  fixtures::expect_near_cartpole_expert(*m.greedy_policy());
  EXPECT_GT(m.history.val_top1.back(), 0.8);
}

}  // namespace
}  // namespace batchirl::il
