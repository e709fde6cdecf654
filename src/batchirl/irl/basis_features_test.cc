#include "batchirl/irl/basis_features.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl::irl {
namespace {

// Gymnasium boxes: MountainCar-v0 and CartPole-v0 (velocities "unbounded" at float32 max).
const std::vector<float> kCarLow = {-1.2f, -0.07f}, kCarHigh = {0.6f, 0.07f};
const float kMax = std::numeric_limits<float>::max();
const std::vector<float> kPoleHigh = {4.8f, kMax, 0.41887903f, kMax};
const std::vector<float> kPoleLow = {-4.8f, -kMax, -0.41887903f, -kMax};

TEST(SampleBox, UniformInsideBoundsNormalWhereUnbounded) {
  Pcg64 rng(1);
  Eigen::MatrixXd s = sample_box(kPoleLow, kPoleHigh, 20000, rng);
  EXPECT_GE(s.col(0).minCoeff(), -4.8);
  EXPECT_LE(s.col(0).maxCoeff(), 4.8);
  EXPECT_NEAR(s.col(0).mean(), 0.0, 0.1);
  EXPECT_NEAR(s.col(0).squaredNorm() / 20000.0, 4.8 * 4.8 / 3.0, 0.2);  // U(-a, a) variance a^2/3
  EXPECT_NEAR(s.col(1).squaredNorm() / 20000.0, 1.0, 0.05);             // N(0, 1)
  EXPECT_LT(s.col(1).cwiseAbs().maxCoeff(), 10.0);
  std::vector<float> bad_low = {1.0f}, bad_high = {0.0f};
  EXPECT_THROW(sample_box(bad_low, bad_high, 4, rng), Error);
  EXPECT_THROW(sample_box(kCarLow, kPoleHigh, 4, rng), Error);
  EXPECT_THROW(sample_box(kCarLow, kCarHigh, 0, rng), Error);
}

TEST(GaussianKernelBasis, MountainCarShapeAndKmeansFixedPoint) {
  Pcg64 rng(3);
  Eigen::MatrixXd states = sample_box(kCarLow, kCarHigh, 3000, rng);
  BasisFeatures b = BasisFeatures::gaussian_kernel(states, 3);
  EXPECT_EQ(b.state_dim(), 25);
  EXPECT_EQ(b.dim(), 75);
  EXPECT_EQ(b.obs_dim(), 2);

  const Eigen::MatrixXd x =
      (states.rowwise() - b.mean().transpose()).array().rowwise() / b.scale().transpose().array();
  // Lloyd's fixed point: every centre is the mean of the fit states nearest to it.
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(25, 2);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(25);
  double worst = 0.0;
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    Eigen::Index j = 0;
    double d2 = (b.centres().rowwise() - x.row(r)).rowwise().squaredNorm().minCoeff(&j);
    worst = std::max(worst, std::sqrt(d2));
    sum.row(j) += x.row(r);
    count[j] += 1.0;
  }
  for (int j = 0; j < 25; ++j) {
    ASSERT_GT(count[j], 0.0);
    EXPECT_LE((sum.row(j) / count[j] - b.centres().row(j)).norm(), 1e-9) << j;
  }
  // 25 centres tile the standardised box (side ~3.46): no fit state is far from a centre.
  EXPECT_LT(worst, 0.8);
  // sigma = median pairwise centre distance.
  std::vector<double> dist;
  for (int i = 0; i < 25; ++i)
    for (int j = i + 1; j < 25; ++j)
      dist.push_back((b.centres().row(i) - b.centres().row(j)).norm());
  std::sort(dist.begin(), dist.end());
  EXPECT_DOUBLE_EQ(b.sigma(), dist[dist.size() / 2]);

  // At a centre (mapped back to raw coordinates) its own component is exactly 1.
  Eigen::VectorXd raw = b.centres().row(7).transpose().cwiseProduct(b.scale()) + b.mean();
  Eigen::VectorXd psi = b.state_features(raw);
  EXPECT_NEAR(psi[7], 1.0, 1e-12);
  EXPECT_GT(psi.minCoeff(), 0.0);
  EXPECT_LE(psi.maxCoeff(), 1.0 + 1e-12);
  // And by hand for another component.
  Eigen::VectorXd xs = (raw - b.mean()).cwiseQuotient(b.scale());
  double d2 = (xs - b.centres().row(3).transpose()).squaredNorm();
  EXPECT_NEAR(psi[3], std::exp(-d2 / (2.0 * b.sigma() * b.sigma())), 1e-14);

  std::vector<float> obs = {-0.5f, 0.01f};
  Eigen::VectorXd phi = b.features(obs, 2);
  Eigen::VectorXd s = b.state_features(obs);
  EXPECT_EQ(phi.size(), 75);
  EXPECT_EQ(phi.head(50).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(phi.tail(25), s);
}

TEST(GaussianKernelBasis, SeededFromTheBox) {
  BasisFeatures a = BasisFeatures::gaussian_kernel(kCarLow, kCarHigh, 3, {.fit_samples = 2000});
  BasisFeatures b = BasisFeatures::gaussian_kernel(kCarLow, kCarHigh, 3, {.fit_samples = 2000});
  BasisFeatures c =
      BasisFeatures::gaussian_kernel(kCarLow, kCarHigh, 3, {.fit_samples = 2000, .seed = 1});
  EXPECT_EQ(a.centres(), b.centres());
  EXPECT_NE(a.centres(), c.centres());
  // Standardiser from uniform box samples: mean near the box centre, sd near width / sqrt(12).
  EXPECT_NEAR(a.mean()[0], -0.3, 0.05);
  EXPECT_NEAR(a.scale()[0], 1.8 / std::sqrt(12.0), 0.02);
  EXPECT_NEAR(a.scale()[1], 0.14 / std::sqrt(12.0), 0.002);
}

TEST(RandomFourierBasis, CartPoleShapeAndFormula) {
  BasisFeatures b = BasisFeatures::random_fourier(kPoleLow, kPoleHigh, 2);
  EXPECT_EQ(b.state_dim(), 100);
  EXPECT_EQ(b.dim(), 200);
  EXPECT_EQ(b.weights().rows(), 100);
  EXPECT_GE(b.offsets().minCoeff(), 0.0);
  EXPECT_LT(b.offsets().maxCoeff(), 2.0 * std::numbers::pi);
  std::vector<float> obs = {0.1f, -0.5f, 0.02f, 1.5f};
  Eigen::VectorXd psi = b.state_features(obs);
  Eigen::VectorXd x(4);
  for (int i = 0; i < 4; ++i)
    x[i] = (obs[static_cast<std::size_t>(i)] - b.mean()[i]) / b.scale()[i];
  for (int r = 0; r < 100; ++r) {
    double z = std::sqrt(2.0 / 25.0) * std::cos(b.weights().row(r).dot(x) + b.offsets()[r]);
    EXPECT_NEAR(psi[r], z, 1e-14);
  }
  EXPECT_LE(psi.cwiseAbs().maxCoeff(), std::sqrt(2.0 / 25.0) + 1e-15);
  Eigen::VectorXd phi = b.features(obs, 0);
  EXPECT_EQ(phi.head(100), psi);
  EXPECT_EQ(phi.tail(100).cwiseAbs().maxCoeff(), 0.0);
  // Velocities are drawn N(0, 1), so their scale is about 1, not 1e38.
  EXPECT_NEAR(b.scale()[1], 1.0, 0.05);
}

TEST(RandomFourierBasis, ApproximatesTheSumOfRbfKernels) {
  // With many components, z(x).z(y) -> sum over the gamma blocks of exp(-gamma |x~ - y~|^2),
  // which pins W ~ N(0, 2 gamma) per block and the sqrt(2 / D) scale.
  RandomFourierSettings s;
  s.components_per_gamma = 20000;
  s.fit_samples = 2000;
  BasisFeatures b = BasisFeatures::random_fourier(kCarLow, kCarHigh, 3, s);
  const std::vector<std::vector<float>> pts = {
      {-0.5f, 0.0f}, {-0.45f, 0.005f}, {0.0f, -0.03f}, {0.5f, 0.06f}};
  for (const auto& p : pts) {
    for (const auto& q : pts) {
      Eigen::VectorXd zp = b.state_features(p), zq = b.state_features(q);
      Eigen::VectorXd xp(2), xq(2);
      for (int i = 0; i < 2; ++i) {
        xp[i] = (p[static_cast<std::size_t>(i)] - b.mean()[i]) / b.scale()[i];
        xq[i] = (q[static_cast<std::size_t>(i)] - b.mean()[i]) / b.scale()[i];
      }
      double d2 = (xp - xq).squaredNorm();
      double expected = 0.0;
      for (double g : s.gammas) expected += std::exp(-g * d2);
      EXPECT_NEAR(zp.dot(zq), expected, 0.06);
    }
  }
}

TEST(BasisFeatures, BadInputsThrow) {
  BasisFeatures g = BasisFeatures::gaussian_kernel(kCarLow, kCarHigh, 3, {.fit_samples = 500});
  std::vector<float> obs = {0.0f, 0.0f};
  EXPECT_THROW(g.features(obs, 3), Error);
  EXPECT_THROW(g.features(obs, -1), Error);
  std::vector<float> wrong = {0.0f};
  EXPECT_THROW(g.features(wrong, 0), Error);
  std::vector<float> nan = {0.0f, std::nanf("")};
  EXPECT_THROW(g.features(nan, 0), Error);
  EXPECT_THROW(BasisFeatures::gaussian_kernel(kCarLow, kCarHigh, 0), Error);
  EXPECT_THROW(BasisFeatures::gaussian_kernel(kCarLow, kCarHigh, 3, {.components = 1}), Error);
  EXPECT_THROW(BasisFeatures::gaussian_kernel(kCarLow, kCarHigh, 3, {.fit_samples = 10}), Error);
  Eigen::MatrixXd same = Eigen::MatrixXd::Ones(30, 2);
  EXPECT_THROW(BasisFeatures::gaussian_kernel(same, 3), Error);
  Eigen::MatrixXd with_nan = Eigen::MatrixXd::Zero(30, 2);
  with_nan(4, 1) = std::nan("");
  EXPECT_THROW(BasisFeatures::random_fourier(with_nan, 2), Error);
  RandomFourierSettings bad;
  bad.gammas = {0.1, -1.0};
  EXPECT_THROW(BasisFeatures::random_fourier(kCarLow, kCarHigh, 2, bad), Error);
  bad = {};
  bad.gammas.clear();
  EXPECT_THROW(BasisFeatures::random_fourier(kCarLow, kCarHigh, 2, bad), Error);
}

}  // namespace
}  // namespace batchirl::irl
