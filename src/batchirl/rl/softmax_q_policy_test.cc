#include "batchirl/rl/softmax_q_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "batchirl/core/error.h"

namespace batchirl::rl {
namespace {

// A linear Q-network with zero weights: Q(s, ·) = bias for every s.
std::shared_ptr<QPolicy> constant_q_policy(const std::vector<float>& q) {
  const int na = static_cast<int>(q.size());
  nn::Network<float> net(q_architecture(2, na, {}), 1);
  net.weight(0, 0).setZero();
  for (int a = 0; a < na; ++a) net.bias(0, 0)[a] = q[a];
  return std::make_shared<QPolicy>(std::move(net), std::nullopt);
}

TEST(SoftmaxQPolicy, ProbabilitiesAreSoftmaxOfQOverTau) {
  const auto q = constant_q_policy({1.0f, 2.0f, 0.5f});
  RowMatrixF obs(2, 2), probs, scores;
  obs << 0.3f, -1.0f, 7.0f, 2.0f;
  RowMatrixF qv;
  q->q_values(obs, qv);
  ASSERT_FLOAT_EQ(qv(0, 1), 2.0f);  // the network really is Q = bias
  SoftmaxQPolicy p(q, 0.5);
  p.probabilities(obs, probs);
  // By hand: exp(Q/0.5) = e^2, e^4, e^1 over their sum.
  const double z = std::exp(2.0) + std::exp(4.0) + std::exp(1.0);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(probs(i, 0), std::exp(2.0) / z, 1e-6);
    EXPECT_NEAR(probs(i, 1), std::exp(4.0) / z, 1e-6);
    EXPECT_NEAR(probs(i, 2), std::exp(1.0) / z, 1e-6);
    EXPECT_NEAR(probs.row(i).sum(), 1.0, 1e-6);
  }
  EXPECT_NEAR(probs(0, 1), 0.8437947, 1e-6);  // e^4 / (e^2 + e^4 + e) as a number
  // τ = 1: plain softmax of Q.
  SoftmaxQPolicy p1(q, 1.0);
  p1.probabilities(obs, probs);
  const double z1 = std::exp(1.0) + std::exp(2.0) + std::exp(0.5);
  EXPECT_NEAR(probs(0, 2), std::exp(0.5) / z1, 1e-6);
  // Scores are the Q-values, as the greedy policy's.
  p.action_scores(obs, scores);
  EXPECT_EQ(scores, qv);
  EXPECT_EQ(p.num_actions(), 3);
  EXPECT_EQ(p.obs_dim(), 2);
}

TEST(SoftmaxQPolicy, SmallTauIsGreedyLargeTauUniform) {
  const auto q = constant_q_policy({1.0f, 1.25f, -3.0f});
  RowMatrixF obs = RowMatrixF::Zero(1, 2), probs, greedy;
  q->probabilities(obs, greedy);
  SoftmaxQPolicy(q, 1e-3).probabilities(obs, probs);
  EXPECT_EQ(probs, greedy);  // e^(-250) rounds to 0 in float: exactly one-hot
  SoftmaxQPolicy(q, 0.05).probabilities(obs, probs);
  EXPECT_GT(probs(0, 1), 0.99);
  EXPECT_LT(probs(0, 1), 1.0);
  SoftmaxQPolicy(q, 1e6).probabilities(obs, probs);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(probs(0, a), 1.0 / 3.0, 1e-5);
  // Huge Q-values do not overflow.
  SoftmaxQPolicy(constant_q_policy({1e30f, 0.0f}), 1.0).probabilities(obs, probs);
  EXPECT_EQ(probs(0, 0), 1.0f);
  EXPECT_EQ(probs(0, 1), 0.0f);
}

TEST(SoftmaxQPolicy, TauMustBeFiniteAndPositive) {
  const auto q = constant_q_policy({0.0f, 1.0f});
  for (double tau : {0.0, -1.0, std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::quiet_NaN()})
    EXPECT_THROW(SoftmaxQPolicy(q, tau), Error) << tau;
  EXPECT_THROW(SoftmaxQPolicy(nullptr, 1.0), Error);
}

}  // namespace
}  // namespace batchirl::rl
