// Offline ValueDICE: J's gradient for both players (ν descends, π ascends) and its definition, a
// hand-built chain (the expert's action), CartPole-v1 from the committed expert, determinism,
// model files and bad settings.
#include "batchirl/il/valuedice.h"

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

MatD dice_matrix(Pcg64& rng, Eigen::Index rows, Eigen::Index cols) {
  MatD m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.normal();
  return m;
}

struct DiceBatch {
  MatD x, next, starts;
  std::vector<int> actions = {0, 1, 2, 1, 0, 2};
  std::vector<double> not_done = {1, 1, 0, 1, 0, 1};  // two terminal transitions
};
DiceBatch dice_batch() {
  Pcg64 rng(5);
  DiceBatch b;
  b.x = dice_matrix(rng, 6, 3);
  b.next = dice_matrix(rng, 6, 3);
  b.starts = dice_matrix(rng, 2, 3);
  return b;
}

TEST(ValueDiceObjective, NuDescendsAndThePolicyAscendsJ) {
  for (double alpha : {0.0, 0.1, 0.5}) {
    ValueDiceSettings s;
    s.hidden = {5, 4};
    s.nu_hidden = {4};
    s.alpha = alpha;
    s.gamma = 0.9;
    nn::Network<double> pi(valuedice_policy_architecture(s, 3, 3), 11);
    nn::Network<double> nu(valuedice_nu_architecture(s, 3, 3), 12);
    const DiceBatch b = dice_batch();
    ValueDiceObjective<double> obj(s);
    auto j = [&] {
      return obj.evaluate(pi, nu, b.x, b.actions, b.next, b.not_done, b.starts, false).total;
    };
    auto minus_j = [&] { return -j(); };
    pi.zero_grad();
    nu.zero_grad();
    const auto t = obj.evaluate(pi, nu, b.x, b.actions, b.next, b.not_done, b.starts, true);
    EXPECT_NEAR(t.total, t.log_term - t.initial - t.replay, 1e-12);
    const nn::Vector<double> g_nu = nu.grads(), g_pi = pi.grads();
    const std::string what = "α " + std::to_string(alpha);
    nn::testing::expect_gradient(j, nu.params().data(), g_nu.data(), nu.num_params(), what + " ν");
    nn::testing::expect_gradient(minus_j, pi.params().data(), g_pi.data(), pi.num_params(),
                                 what + " π");
  }
}

TEST(ValueDiceObjective, TermsMatchTheirDefinitions) {
  ValueDiceSettings s;
  s.alpha = 0.2;
  nn::Network<double> pi(valuedice_policy_architecture(s, 3, 3), 3);
  nn::Network<double> nu(valuedice_nu_architecture(s, 3, 3), 4);
  const DiceBatch b = dice_batch();
  ValueDiceObjective<double> obj(s);
  const auto t = obj.evaluate(pi, nu, b.x, b.actions, b.next, b.not_done, b.starts, false);
  auto nu_of = [&](const MatD& x) {
    MatD in;
    nu_inputs<double>(x, 3, in);
    const MatD out = nu.predict(0, in);
    return MatD(out.reshaped<Eigen::RowMajor>(x.rows(), 3));
  };
  const MatD v = nu_of(b.x), vn = nu_of(b.next), v0 = nu_of(b.starts);
  const MatD ln = pi.predict(0, b.next), l0 = pi.predict(0, b.starts);
  auto value = [](const MatD& logits, const MatD& nu_row, int r) {
    const Eigen::ArrayXd p = logits.row(r).array().exp() / logits.row(r).array().exp().sum();
    return (p * nu_row.row(r).transpose().array()).sum();
  };
  double sum_exp = 0, mean_e = 0;
  for (int i = 0; i < 6; ++i) {
    const double e = v(i, b.actions[i]) - s.gamma * b.not_done[i] * value(ln, vn, i);
    sum_exp += std::exp(e) / 6;
    mean_e += e / 6;
  }
  const double initial = (1 - s.alpha) * (1 - s.gamma) * (value(l0, v0, 0) + value(l0, v0, 1)) / 2;
  EXPECT_NEAR(t.log_term, std::log(sum_exp), 1e-12);
  EXPECT_NEAR(t.initial, initial, 1e-12);
  EXPECT_NEAR(t.replay, s.alpha * mean_e, 1e-12);
}

ValueDiceSettings dice_chain_settings() {
  ValueDiceSettings s;
  s.steps = 3000;
  s.eval_every = 1000;
  // The paper's two timescales (ν 100× the policy's rate, so ν tracks its best response), with
  // both rates 10× faster than its 1e-5 / 1e-3 so that a unit test's 3000 steps suffice.
  s.adam.lr = 1e-4;
  s.nu_adam.lr = 1e-2;
  return s;
}

// The expert moves right everywhere. With the penalty, ν stays bounded and close to 1-Lipschitz
// in its one-hot action too (the two actions' ν within 2 of each other at every state), and
// the policy takes the expert's action. Without it (the ablation), ν at the action the expert
// never takes runs away.
TEST(ValueDiceChain, LearnsTheExpertsActionWithNuHeldByThePenalty) {
  const Split split = split_episodes(chain_demos(9), {0.7, 1});
  const RowMatrixF states = RowMatrixF::Identity(4, 4).topRows(3);
  const ValueDiceModel m = train_valuedice(split, dice_chain_settings(), 4);
  RowMatrixF greedy;
  m.greedy_policy()->probabilities(states, greedy);
  const RowMatrixF logits = m.logits(states), nu = m.nu_values(states);
  for (int s = 0; s < 3; ++s) {
    EXPECT_EQ(greedy(s, 1), 1.0f) << "state " << s << ": logits " << logits.row(s) << ", ν "
                                  << nu.row(s);
    EXPECT_LT(std::abs(nu(s, 0) - nu(s, 1)), 2.0) << "state " << s << ": ν " << nu.row(s);
  }
  EXPECT_LT(nu.cwiseAbs().maxCoeff(), 100.0);
  EXPECT_GT(m.history.val_top1.back(), 0.99);
  EXPECT_EQ(m.history.steps.back(), 3000);

  ValueDiceSettings unpenalised = dice_chain_settings();
  unpenalised.nu_gradient_penalty = 0;
  const ValueDiceModel loose = train_valuedice(split, unpenalised, 4);
  EXPECT_GT(loose.nu_values(states).cwiseAbs().maxCoeff(), 1e4);
}

TEST(ValueDiceChain, SameSeedSameNetworksAndTheFilesRoundTrip) {
  batchirl::testing::TempDir dir;
  const Split split = split_episodes(chain_demos(6), {0.7, 1});
  ValueDiceSettings s = dice_chain_settings();
  s.steps = 300;
  const ValueDiceModel a = train_valuedice(split, s, 8), b = train_valuedice(split, s, 8),
                       c = train_valuedice(split, s, 9);
  EXPECT_TRUE(a.network.params() == b.network.params());
  EXPECT_TRUE(a.nu.params() == b.nu.params());
  EXPECT_FALSE(a.network.params() == c.network.params());
  save_valuedice(dir / "pi.h5", dir / "nu.h5", a);
  const ValueDiceModel back = load_valuedice(dir / "pi.h5", dir / "nu.h5");
  EXPECT_TRUE(back.network.params() == a.network.params());
  EXPECT_TRUE(back.nu.params() == a.nu.params());
  EXPECT_EQ(back.history.steps, a.history.steps);
  const RowMatrixF states = RowMatrixF::Identity(4, 4);
  RowMatrixF scores;
  load_policy_file(dir / "pi.h5")->action_scores(states, scores);
  EXPECT_TRUE(scores == a.logits(states));
  EXPECT_THROW(load_valuedice(dir / "nu.h5", dir / "pi.h5"), Error);  // kinds swapped
}

TEST(ValueDiceSettingsTest, BadValuesAreOneLineErrorsNamingTheKey) {
  auto error_of = [](const nlohmann::json& j) -> std::string {
    try {
      settings_from_json<ValueDiceSettings>(j, "run.toml: valuedice");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of({{"alpha", 1.0}}), "run.toml: valuedice.alpha: must be in [0, 1), got 1");
  EXPECT_EQ(error_of({{"nu_adam", {{"lr", 0.0}}}}),
            "run.toml: valuedice.nu_adam.lr: must be > 0, got 0");
  EXPECT_EQ(error_of({{"adam", {{"lr", -1.0}}}}),
            "run.toml: valuedice.adam.lr: must be > 0, got -1");
  EXPECT_NE(error_of({{"alhpa", 1}}).find("unknown key 'alhpa'"), std::string::npos);
  Split split = split_episodes(chain_demos(3), {0.7, 1});
  split.train.action_kind = ActionKind::kContinuous;
  EXPECT_THROW(train_valuedice(split, ValueDiceSettings{}, 0), Error);
}

// CartPole-v1 from the committed expert (CartPole-v0's Q-network, greedy): 3 demonstration
// episodes, the defaults but 2000 steps of batch 64 (a unit test's budget). The greedy policy's
// return must be near the expert's.
TEST(ValueDiceCartPole, GreedyPolicyReturnIsNearTheExperts) {
  ValueDiceSettings s;
  s.steps = 2000;
  s.batch_size = 64;
  const ValueDiceModel m = train_valuedice(fixtures::cartpole_expert_split(), s, 0);
  fixtures::expect_near_cartpole_expert(*m.greedy_policy());
  EXPECT_GT(m.history.val_top1.back(), 0.8);
}

}  // namespace
}  // namespace batchirl::il
