#include "batchirl/rl/gaussian_policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "batchirl/core/error.h"

namespace batchirl::rl {
namespace {

// μ(s) = s·W + b with W = [[1, 0], [0.5, -1]], b = (0.1, -0.2); σ = (0.5, 1).
GaussianPolicy linear_policy(float shift = 0.0f) {
  nn::Network<float> net(GaussianPolicy::architecture(2, 2));
  net.weight(0, 0) << 1.0f, 0.0f, 0.5f, -1.0f;
  net.bias(0, 0) << 0.1f + shift, -0.2f;
  net.vector("log_std") << std::log(0.5f), 0.0f;
  return GaussianPolicy(std::move(net));
}

TEST(GaussianPolicyTest, ShapeAndSpace) {
  const GaussianPolicy pi = linear_policy();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(pi.obs_dim(), 2);
  EXPECT_EQ(pi.act_dim(), 2);
  EXPECT_EQ(pi.num_actions(), 0);
  EXPECT_EQ(pi.action_space(), ActionSpace::box(2, -inf, inf));
  EXPECT_EQ(pi.name(), "gaussian");
  RowMatrixF obs = RowMatrixF::Zero(1, 2), probs;
  EXPECT_THROW(pi.probabilities(obs, probs), Error);
  // An MLP mean with hidden layers, log_std from its init value.
  const GaussianPolicy mlp(nn::Network<float>(GaussianPolicy::architecture(3, 1, {8, 8}, -1.0), 7));
  EXPECT_EQ(mlp.log_std(), std::vector<double>{-1.0});
  RowMatrixF mu;
  const RowMatrixF ones = RowMatrixF::Ones(4, 3);
  mlp.mean(ones, mu);
  EXPECT_EQ(mu.rows(), 4);
  EXPECT_EQ(mu.cols(), 1);
}

TEST(GaussianPolicyTest, RejectsNetworksWithoutMeanOrLogStd) {
  nn::Architecture no_std = GaussianPolicy::architecture(2, 2);
  no_std.vectors.clear();
  EXPECT_THROW(GaussianPolicy{nn::Network<float>(no_std)}, Error);
  nn::Architecture wide_std = GaussianPolicy::architecture(2, 2);
  wide_std.vectors[0].size = 3;
  EXPECT_THROW(GaussianPolicy{nn::Network<float>(wide_std)}, Error);
  nn::Architecture renamed = GaussianPolicy::architecture(2, 2);
  renamed.parts[0].name = "mu";
  EXPECT_THROW(GaussianPolicy{nn::Network<float>(renamed)}, Error);
  EXPECT_THROW(GaussianPolicy(nn::Network<float>(GaussianPolicy::architecture(2, 2)),
                              nn::make_normalizer({0, 0, 0}, {1, 1, 1})),
               Error);
}

TEST(GaussianPolicyTest, LogProbMatchesHandComputation) {
  const GaussianPolicy pi = linear_policy();
  RowMatrixF obs(2, 2);
  obs << 2, 1, 0, 0;
  // Row 0: μ = (2.6, -1.2), a = (3.1, 0.8): z = (1, 2), so
  //   log π = −(1 + 4)/2 − log 0.5 − log 1 − 2·log(2π)/2 = −2.5 + log 2 − log(2π).
  // Row 1: a = μ = (0.1, −0.2): log π = log 2 − log(2π).
  ActionBatch a{ActionKind::kContinuous, {}, RowMatrixF(2, 2)};
  a.values << 3.1f, 0.8f, 0.1f, -0.2f;
  std::vector<double> lp;
  pi.log_prob(obs, a, lp);
  ASSERT_EQ(lp.size(), 2u);
  EXPECT_NEAR(lp[0], -2.5 + std::log(2.0) - std::log(2 * M_PI), 1e-5);
  EXPECT_NEAR(lp[1], std::log(2.0) - std::log(2 * M_PI), 1e-6);
  // The wrong kind, width or count of actions.
  EXPECT_THROW(pi.log_prob(obs, ActionBatch{ActionKind::kDiscrete, {0, 1}, {}}, lp), Error);
  EXPECT_THROW(pi.log_prob(obs, ActionBatch{ActionKind::kContinuous, {}, RowMatrixF(2, 1)}, lp),
               Error);
  EXPECT_THROW(pi.log_prob(obs, ActionBatch{ActionKind::kContinuous, {}, RowMatrixF(3, 2)}, lp),
               Error);
}

TEST(GaussianPolicyTest, GreedyIsTheMeanAndDrawsHaveItsMeanAndStd) {
  const GaussianPolicy pi = linear_policy();
  const int n = 20000;
  RowMatrixF obs(n, 2);
  obs.col(0).setConstant(2.0f);
  obs.col(1).setConstant(1.0f);
  ActionBatch a;
  const RowMatrixF first = obs.topRows(1);
  pi.act(first, nullptr, a);
  EXPECT_EQ(a.kind, ActionKind::kContinuous);
  ASSERT_EQ(a.values.rows(), 1);
  EXPECT_FLOAT_EQ(a.values(0, 0), 2.6f);
  EXPECT_FLOAT_EQ(a.values(0, 1), -1.2f);

  Pcg64 rng(11);
  pi.act(obs, &rng, a);
  ASSERT_EQ(a.values.rows(), n);
  const Eigen::MatrixXd v = a.values.cast<double>();
  const Eigen::RowVector2d mean = v.colwise().mean();
  const Eigen::MatrixXd centred = v.rowwise() - mean;
  const Eigen::Matrix2d cov = centred.transpose() * centred / n;
  // Mean within 4 standard errors, std within about 8 of theirs, no correlation.
  EXPECT_NEAR(mean(0), 2.6, 4 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(mean(1), -1.2, 4 * 1.0 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(cov(0, 0)), 0.5, 0.02);
  EXPECT_NEAR(std::sqrt(cov(1, 1)), 1.0, 0.04);
  EXPECT_NEAR(cov(0, 1) / std::sqrt(cov(0, 0) * cov(1, 1)), 0.0, 0.03);
  // Reproducible from the seed.
  Pcg64 again(11);
  ActionBatch b;
  pi.act(obs, &again, b);
  EXPECT_TRUE(a.values == b.values);
}

// With Box components the mixture's density is Σ λ_j π_j(a|s) and a draw picks a component first.
TEST(GaussianPolicyTest, MixtureOfGaussians) {
  auto left = std::make_shared<GaussianPolicy>(linear_policy(-10.0f));
  auto right = std::make_shared<GaussianPolicy>(linear_policy(10.0f));
  MixturePolicy mix({left, right}, {0.25, 0.75});
  EXPECT_EQ(mix.action_space(), left->action_space());
  RowMatrixF obs = RowMatrixF::Zero(3, 2);
  ActionBatch a{ActionKind::kContinuous, {}, RowMatrixF(3, 2)};
  a.values << -9.9f, -0.2f, 10.1f, -0.2f, 0.1f, 0.5f;
  std::vector<double> lp, lp_left, lp_right;
  mix.log_prob(obs, a, lp);
  left->log_prob(obs, a, lp_left);
  right->log_prob(obs, a, lp_right);
  for (int i = 0; i < 3; ++i) {
    const double want = std::log(0.25 * std::exp(lp_left[i]) + 0.75 * std::exp(lp_right[i]));
    EXPECT_NEAR(lp[i], want, 1e-9 * std::abs(want)) << i;
  }
  // Far from both means the densities underflow in exp; log-sum-exp keeps a finite value.
  a.values.row(2) << 0.1f, 60.0f;
  mix.log_prob(obs, a, lp);
  left->log_prob(obs, a, lp_left);
  right->log_prob(obs, a, lp_right);
  ASSERT_EQ(std::exp(lp_left[2]), 0.0);
  ASSERT_EQ(std::exp(lp_right[2]), 0.0);
  const double top = std::max(lp_left[2], lp_right[2]);
  const double want =
      top + std::log(0.25 * std::exp(lp_left[2] - top) + 0.75 * std::exp(lp_right[2] - top));
  EXPECT_NEAR(lp[2], want, 1e-9 * std::abs(want));

  RowMatrixF many = RowMatrixF::Zero(4000, 2);
  ActionBatch draws;
  EXPECT_THROW(mix.act(many, nullptr, draws), Error);
  Pcg64 rng(3);
  mix.act(many, &rng, draws);
  int right_side = 0;
  for (int i = 0; i < draws.values.rows(); ++i) right_side += draws.values(i, 0) > 0;
  EXPECT_NEAR(right_side, 3000, 120);
}

}  // namespace
}  // namespace batchirl::rl
