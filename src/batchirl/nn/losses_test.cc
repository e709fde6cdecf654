#include "batchirl/nn/losses.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/nn/gradcheck.h"

namespace batchirl::nn {
namespace {

using MatD = RowMatrix<double>;
using VecD = Vector<double>;
using testing::expect_gradient;

MatD random_matrix(Pcg64& rng, int rows, int cols, double scale = 1.0) {
  MatD m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = scale * rng.normal();
  return m;
}

TEST(NnLossesTest, CrossEntropyValueAndGradient) {
  MatD logits(2, 3);
  logits << 1, 2, 3, 0, 0, 0;
  std::vector<int> labels = {2, 0};
  MatD d;
  const double loss = softmax_cross_entropy<double>(logits, labels, d);
  const double l0 = std::log(std::exp(1.0) + std::exp(2.0) + std::exp(3.0)) - 3.0;
  EXPECT_NEAR(loss, (l0 + std::log(3.0)) / 2, 1e-15);
  Pcg64 rng(1);
  MatD x = random_matrix(rng, 5, 4);
  std::vector<int> y = {0, 3, 1, 1, 2};
  MatD grad;
  softmax_cross_entropy<double>(x, y, grad);
  MatD scratch;
  expect_gradient([&] { return softmax_cross_entropy<double>(x, y, scratch); }, x.data(),
                  grad.data(), x.size(), "ce");
}

TEST(NnLossesTest, SoftmaxIsStableForHugeLogits) {
  MatD logits(1, 3);
  logits << 1000, 0, -1000;
  MatD p, lp, d;
  softmax<double>(logits, p);
  log_softmax<double>(logits, lp);
  EXPECT_NEAR(p(0, 0), 1.0, 1e-15);
  EXPECT_EQ(lp(0, 0), 0.0);
  EXPECT_EQ(lp(0, 1), -1000.0);
  std::vector<int> label = {2};
  EXPECT_NEAR(softmax_cross_entropy<double>(logits, label, d), 2000.0, 1e-9);
  EXPECT_TRUE(d.allFinite());
  RowMatrix<float> lf = logits.cast<float>(), pf;
  softmax<float>(lf, pf);
  EXPECT_TRUE(pf.allFinite());
  EXPECT_NEAR(pf.sum(), 1.0f, 1e-6f);
}

TEST(NnLossesTest, CrossEntropyRejectsBadLabels) {
  MatD logits = MatD::Zero(2, 3), d;
  std::vector<int> bad = {0, 3}, short_labels = {0};
  EXPECT_THROW(softmax_cross_entropy<double>(logits, bad, d), Error);
  EXPECT_THROW(softmax_cross_entropy<double>(logits, short_labels, d), Error);
  std::vector<int> neg = {-1};
  EXPECT_THROW(one_hot<double>(neg, 3, d), Error);
}

TEST(NnLossesTest, MseBothReductions) {
  MatD p(2, 2), t(2, 2), d;
  p << 1, 2, 3, 4;
  t << 0, 0, 0, 0;
  EXPECT_DOUBLE_EQ(mse<double>(p, t, d, MseReduction::kMeanAll), 30.0 / 4);
  EXPECT_DOUBLE_EQ(mse<double>(p, t, d, MseReduction::kSumFeaturesMeanBatch), 30.0 / 2);
  Pcg64 rng(2);
  MatD x = random_matrix(rng, 3, 4), y = random_matrix(rng, 3, 4), grad, scratch;
  for (MseReduction r : {MseReduction::kMeanAll, MseReduction::kSumFeaturesMeanBatch}) {
    mse<double>(x, y, grad, r);
    expect_gradient([&] { return mse<double>(x, y, scratch, r); }, x.data(), grad.data(), x.size(),
                    "mse");
  }
  MatD wrong = MatD::Zero(3, 3);
  EXPECT_THROW(mse<double>(x, wrong, grad), Error);
}

TEST(NnLossesTest, GaussianNllValueAndGradients) {
  MatD mean = MatD::Zero(1, 1), target = MatD::Ones(1, 1), d;
  VecD log_std = VecD::Zero(1), d_ls;
  EXPECT_NEAR(gaussian_nll<double>(mean, log_std, target, d, d_ls), 0.5 + 0.5 * std::log(2 * M_PI),
              1e-15);
  Pcg64 rng(3);
  MatD mu = random_matrix(rng, 4, 3), x = random_matrix(rng, 4, 3), g_mu, s1;
  VecD ls(3), g_ls, s2;
  ls << 0.2, -0.4, 0.0;
  gaussian_nll<double>(mu, ls, x, g_mu, g_ls);
  auto f = [&] { return gaussian_nll<double>(mu, ls, x, s1, s2); };
  expect_gradient(f, mu.data(), g_mu.data(), mu.size(), "nll dmean");
  expect_gradient(f, ls.data(), g_ls.data(), ls.size(), "nll dlogstd");
}

TEST(NnLossesTest, HuberSelectedValuesWeightsAndGradient) {
  MatD q(3, 2), d;
  q << 0.5, 9, 9, 3, -2, 9;  // chosen entries: 0.5, 3, -2
  std::vector<int> actions = {0, 1, 0};
  VecD targets = VecD::Zero(3), td, none;
  // huber(0.5) = 0.125, huber(3) = 2.5, huber(-2) = 1.5
  EXPECT_DOUBLE_EQ(huber_selected<double>(q, actions, targets, none, d, td),
                   (0.125 + 2.5 + 1.5) / 3);
  EXPECT_EQ(td, (VecD(3) << 0.5, 3, -2).finished());
  VecD w(3);
  w << 2, 0, 1;
  EXPECT_DOUBLE_EQ(huber_selected<double>(q, actions, targets, w, d, td), (0.25 + 1.5) / 3);
  MatD expected_d(3, 2);
  expected_d << 2 * 0.5 / 3, 0, 0, 0, -1.0 / 3, 0;
  EXPECT_LT((d - expected_d).norm(), 1e-15);
  Pcg64 rng(4);
  MatD qr = random_matrix(rng, 6, 3, 2.0), grad, scratch;
  std::vector<int> a = {0, 1, 2, 2, 1, 0};
  VecD y = random_matrix(rng, 6, 1), wr = random_matrix(rng, 6, 1).cwiseAbs(), t2;
  huber_selected<double>(qr, a, y, wr, grad, td);
  expect_gradient([&] { return huber_selected<double>(qr, a, y, wr, scratch, t2); }, qr.data(),
                  grad.data(), qr.size(), "huber");
  VecD short_w = VecD::Ones(2);
  EXPECT_THROW(huber_selected<double>(qr, a, y, short_w, grad, td), Error);
}

TEST(NnLossesTest, ArgmaxTiesGoLow) {
  RowMatrix<float> m(2, 3);
  m << 1, 3, 3, -1, -2, -1;
  std::vector<int> out;
  argmax_rows(m, out);
  EXPECT_EQ(out, (std::vector<int>{1, 0}));
}

}  // namespace
}  // namespace batchirl::nn
