#include "batchirl/nn/adam.h"

#include <gtest/gtest.h>

#include "batchirl/core/error.h"

namespace batchirl::nn {
namespace {

using VecD = Vector<double>;

// θ0 = (1, −2), g1 = (0.5, −1), g2 = (0.1, 0.3), lr 0.1, β 0.9/0.999, eps 1e-4.
// Step 1, TF form: m = 0.1·g1 = (0.05, −0.1), v = 0.001·g1² = (2.5e-4, 1e-3),
//   lr_1 = 0.1·sqrt(0.001)/0.1 = 0.0316228; Δθ_0 = 0.0316228·0.05/(0.0158114 + 1e-4) = 0.099372.
// Step 1, paper form: m̂ = g1, v̂ = g1², Δθ_0 = 0.1·0.5/(0.5 + 1e-4) = 0.099980.
// Step 2 (both): m = 0.9·m + 0.1·g2, v = 0.999·v + 0.001·g2², corrections 1 − 0.9², 1 − 0.999².
VecD run_two_steps(bool tf_epsilon) {
  AdamSettings s;
  s.lr = 0.1;
  s.tf_epsilon = tf_epsilon;
  Adam<double> adam(s, 2);
  VecD theta(2), g1(2), g2(2);
  theta << 1.0, -2.0;
  g1 << 0.5, -1.0;
  g2 << 0.1, 0.3;
  adam.step(theta, g1);
  if (tf_epsilon) {
    EXPECT_NEAR(theta[0], 1.0 - 0.0316227766 * 0.05 / (0.0158113883 + 1e-4), 1e-9);
    EXPECT_NEAR(theta[1], -2.0 + 0.0316227766 * 0.1 / (0.0316227766 + 1e-4), 1e-9);
  } else {
    EXPECT_NEAR(theta[0], 1.0 - 0.1 * 0.5 / 0.5001, 1e-12);
    EXPECT_NEAR(theta[1], -2.0 + 0.1 * 1.0 / 1.0001, 1e-12);
  }
  adam.step(theta, g2);
  EXPECT_EQ(adam.steps(), 2);
  return theta;
}

TEST(NnAdamTest, TwoStepsTensorFlowEpsilon) {
  VecD theta = run_two_steps(true);
  EXPECT_NEAR(theta[0], 0.8208195747814689, 1e-12);
  EXPECT_NEAR(theta[1], -1.8576596311610838, 1e-12);
}

TEST(NnAdamTest, TwoStepsPaperEpsilon) {
  VecD theta = run_two_steps(false);
  EXPECT_NEAR(theta[0], 0.8197381694728656, 1e-12);
  EXPECT_NEAR(theta[1], -1.8572309357876022, 1e-12);
}

TEST(NnAdamTest, DefaultsAreTable453) {
  AdamSettings s;
  EXPECT_EQ(s.lr, 3e-4);
  EXPECT_EQ(s.eps, 1e-4);
  EXPECT_EQ(s.beta1, 0.9);
  EXPECT_EQ(s.beta2, 0.999);
}

TEST(NnAdamTest, FloatMatchesDoubleAndRestoreResumes) {
  AdamSettings s;
  Adam<float> af(s, 3);
  Adam<double> ad(s, 3), resumed(s, 3);
  Vector<float> pf = Vector<float>::Constant(3, 0.5f);
  VecD pd = VecD::Constant(3, 0.5), pr;
  for (int t = 0; t < 5; ++t) {
    VecD g = (VecD(3) << 0.1 * t, -0.2, 1.0 / (t + 1)).finished();
    af.step(pf, g.cast<float>());
    ad.step(pd, g);
    if (t == 2) {
      resumed.restore(ad.m(), ad.v(), ad.steps());
      pr = pd;
    } else if (t > 2) {
      resumed.step(pr, g);
    }
  }
  EXPECT_LT((pf.cast<double>() - pd).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(pr, pd);
}

TEST(NnAdamTest, RejectsSizeMismatchAndBadSettings) {
  Adam<double> adam(AdamSettings{}, 3);
  VecD p = VecD::Zero(3), g = VecD::Zero(2);
  EXPECT_THROW(adam.step(p, g), Error);
  AdamSettings bad;
  bad.beta1 = 1.0;
  EXPECT_THROW(Adam<double>(bad, 3), Error);
}

TEST(NnAdamTest, ClipGradNormIsGlobal) {
  VecD g(2);
  g << 3, 4;
  EXPECT_DOUBLE_EQ(clip_grad_norm(g, 1.0), 5.0);
  EXPECT_NEAR(g[0], 0.6, 1e-15);
  EXPECT_NEAR(g[1], 0.8, 1e-15);
  g << 0.3, 0.4;
  EXPECT_DOUBLE_EQ(clip_grad_norm(g, 1.0), 0.5);
  EXPECT_EQ(g, (VecD(2) << 0.3, 0.4).finished());  // below the limit: untouched
  EXPECT_THROW(clip_grad_norm(g, 0.0), Error);
}

TEST(NnAdamTest, PolyakUpdate) {
  VecD target(2), online(2);
  target << 0, 4;
  online << 1, 2;
  polyak_update(target, online, 0.25);
  EXPECT_EQ(target, (VecD(2) << 0.25, 3.5).finished());
  polyak_update(target, online, 1.0);
  EXPECT_EQ(target, online);
  VecD short_online = VecD::Zero(1);
  EXPECT_THROW(polyak_update(target, short_online, 0.5), Error);
  EXPECT_THROW(polyak_update(target, online, 1.5), Error);
}

}  // namespace
}  // namespace batchirl::nn
