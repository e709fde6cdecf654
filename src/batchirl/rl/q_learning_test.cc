#include "batchirl/rl/q_learning.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/nn/losses.h"
#include "batchirl/rl/dqn_test_util.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl::rl {
namespace {

using test_util::same_bits;

TEST(DoubleDqnTargets, OnlineArgmaxTargetValueAndTerminationOnly) {
  // Three transitions. Online Q picks a' (argmax), the target network values it.
  RowMatrixF q_online(3, 3), q_target(3, 3);
  q_online << 0.0f, 5.0f, 1.0f,     // a' = 1
      2.0f, 1.0f, 3.0f,             // a' = 2
      7.0f, 7.0f, 0.0f;             // tie → a' = 0
  q_target << 10.0f, 20.0f, 30.0f,  // the target's own max (30) must not be used
      1.0f, 2.0f, 4.0f, -1.0f, 8.0f, 9.0f;
  const std::vector<float> r{1.0f, 0.5f, -1.0f};
  // Row 0: terminated (no bootstrap). Row 1: truncated by a time limit — the dataset flag that
  // reaches the target is terminated = 0, so it bootstraps. Row 2: an ordinary step.
  const std::vector<uint8_t> terminated{1, 0, 0};
  Eigen::VectorXf y;
  double_dqn_targets(q_online, q_target, r, terminated, 0.5, y);
  EXPECT_FLOAT_EQ(y[0], 1.0f);
  EXPECT_FLOAT_EQ(y[1], 0.5f + 0.5f * 4.0f);
  EXPECT_FLOAT_EQ(y[2], -1.0f + 0.5f * -1.0f);

  // Huber on the chosen actions with PER weights: ½x² inside δ = 1, |x| − ½ beyond.
  RowMatrixF q(3, 3);
  q << 1.5f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f;
  const std::vector<int> actions{0, 2, 1};
  Eigen::VectorXf w(3);
  w << 1.0f, 0.5f, 2.0f;
  RowMatrixF dq;
  Eigen::VectorXf td;
  const double loss = nn::huber_selected<float>(q, actions, y, w, dq, td);
  // td = 0.5, -2.5, 1.5 → huber 0.125, 2.0, 1.0; weighted mean (0.125 + 1.0 + 2.0) / 3.
  EXPECT_NEAR(loss, (0.125 + 0.5 * 2.0 + 2.0 * 1.0) / 3.0, 1e-6);
  EXPECT_FLOAT_EQ(td[1], -2.5f);
  EXPECT_FLOAT_EQ(dq(1, 2), 0.5f * -1.0f / 3.0f);
  EXPECT_FLOAT_EQ(dq(1, 0), 0.0f);
}

TEST(DoubleDqnTargets, SupportPenaltyKeepsTheArgmaxInsideTheSupport) {
  // The learner adds the penalty to the online Q-values at s' before the target rule picks a'.
  RowMatrixF q_online(1, 3), q_target(1, 3), penalty(1, 3);
  q_online << 1.0f, 9.0f, 2.0f;
  q_target << 3.0f, 100.0f, 5.0f;
  penalty << 0.0f, kUnsupportedPenalty, 0.0f;
  const RowMatrixF constrained = q_online + penalty;
  const std::vector<float> r{0.0f};
  const std::vector<uint8_t> term{0};
  Eigen::VectorXf y;
  double_dqn_targets(q_online, q_target, r, term, 1.0, y);
  EXPECT_FLOAT_EQ(y[0], 100.0f);
  double_dqn_targets(constrained, q_target, r, term, 1.0, y);
  EXPECT_FLOAT_EQ(y[0], 5.0f);
}

// Two states, three actions; every transition ends its episode unless `bootstrap`.
Transitions tiny(bool bootstrap) {
  Transitions t;
  t.resize(6, 2);
  for (int i = 0; i < 6; ++i) {
    t.obs.row(i) << (i % 2 ? 0.5f : -0.5f), 0.25f;
    t.next_obs.row(i) << (i % 2 ? -0.5f : 0.5f), 0.25f;
    t.actions[i] = i % 3;
    t.rewards[i] = static_cast<float>(i) * 0.1f;
    t.terminated[i] = bootstrap ? 0 : 1;
  }
  return t;
}

QLearningSettings small() {
  QLearningSettings s;
  s.hidden = {16};
  s.lr = 3e-3;
  s.batch_size = 8;
  s.tau = 0.05;
  s.seed = 9;
  return s;
}

TEST(QLearner, SameSettingsTrainBitIdentically) {
  const Transitions data = tiny(true);
  for (bool prioritized : {true, false}) {
    QLearningSettings s = small();
    s.prioritized = prioritized;
    QLearner a(2, 3, s, 6, 100), b(2, 3, s, 6, 100);
    a.replay().fill();
    b.replay().fill();
    EXPECT_TRUE(same_bits(a.online().params(), a.target().params()));  // target starts equal
    for (int64_t step = 0; step < 50; ++step) {
      const double la = a.update(data, step), lb = b.update(data, step);
      ASSERT_EQ(la, lb);
      ASSERT_TRUE(std::isfinite(la));
    }
    EXPECT_TRUE(same_bits(a.online().params(), b.online().params()));
    EXPECT_TRUE(same_bits(a.target().params(), b.target().params()));
    EXPECT_EQ(a.adam().steps(), 50);
    // Polyak with τ < 1: the target trails the online network.
    EXPECT_FALSE(same_bits(a.online().params(), a.target().params()));
  }
}

TEST(QLearner, TargetRuleIsPluggableAndShapesTheFit) {
  // A rule that ignores the bootstrap: y = 0.7 for every transition. Q(s, a) of the actions in the
  // data converges to it, and the TD loss under the same rule goes to 0.
  int calls = 0;
  TargetRule constant = [&calls](const RowMatrixF& q_online_next, const RowMatrixF& q_target_next,
                                 std::span<const float> rewards, std::span<const uint8_t>, double,
                                 Eigen::VectorXf& y) {
    ++calls;
    EXPECT_EQ(q_online_next.rows(), static_cast<Eigen::Index>(rewards.size()));
    EXPECT_EQ(q_target_next.cols(), 3);
    y.setConstant(static_cast<Eigen::Index>(rewards.size()), 0.7f);
  };
  const Transitions data = tiny(true);
  QLearner learner(2, 3, small(), 6, 100, constant);
  learner.replay().fill();
  const double before = learner.td_loss(data);
  for (int64_t step = 0; step < 1500; ++step) learner.update(data, step);
  EXPECT_EQ(calls, 1 + 1500);
  const double after = learner.td_loss(data);
  EXPECT_LT(after, 1e-4) << "before " << before;
  const RowMatrixF q = learner.online().predict(0, data.obs);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(q(i, data.actions[i]), 0.7f, 0.02f) << i;
  // The default rule on the same data gives another fit.
  QLearner ddqn(2, 3, small(), 6, 100);
  EXPECT_NE(ddqn.td_loss(data), before);
  EXPECT_THROW(QLearner(2, 3, small(), 6, 100, TargetRule()), Error);
}

TEST(QLearner, SupportPenaltyReachesTheTargetRule) {
  Transitions data = tiny(true);
  data.next_penalty.setZero(6, 3);
  data.next_penalty.col(1).setConstant(kUnsupportedPenalty);
  bool saw = false;
  TargetRule spy = [&saw](const RowMatrixF& q_online_next, const RowMatrixF& q_target_next,
                          std::span<const float> rewards, std::span<const uint8_t> terminated,
                          double gamma, Eigen::VectorXf& y) {
    for (Eigen::Index b = 0; b < q_online_next.rows(); ++b) {
      EXPECT_LT(q_online_next(b, 1), -1e8f);  // penalised in the online Q-values ...
      EXPECT_GT(q_online_next(b, 0), -1e8f);
      EXPECT_GT(q_target_next(b, 1), -1e8f);  // ... but not in the target's
    }
    saw = true;
    double_dqn_targets(q_online_next, q_target_next, rewards, terminated, gamma, y);
  };
  QLearner learner(2, 3, small(), 6, 100, spy);
  learner.replay().fill();
  learner.update(data, 0);
  EXPECT_TRUE(saw);
  saw = false;
  learner.td_loss(data);
  EXPECT_TRUE(saw);
}

TEST(QLearner, TdLossOfNothingIsNaN) {
  QLearner learner(2, 3, small(), 6, 100);
  EXPECT_TRUE(std::isnan(learner.td_loss(Transitions{})));
}

}  // namespace
}  // namespace batchirl::rl
