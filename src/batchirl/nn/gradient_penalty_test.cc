// The input-gradient penalty: P against finite differences of the outputs in the input, its
// parameter gradient (the finite difference of parameter gradients) against finite differences
// of P in the parameters, for tanh, ELU and ReLU networks; other gradients kept; float at the
// default step; parts it cannot take.
#include "batchirl/nn/gradient_penalty.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/nn/gradcheck.h"

namespace batchirl::nn {
namespace {

using MatD = RowMatrix<double>;

Architecture penalty_arch(Activation act, int outputs) {
  Architecture a;
  a.input_dim = 3;
  a.parts.push_back(mlp_part("nu", {6, 5}, outputs, act, 1.0));
  return a;
}

MatD penalty_inputs() {
  Pcg64 rng(21);
  MatD x(7, 3);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = 1.5 * rng.normal();
  return x;
}

// P from its definition: each output's input gradient by central differences of predict.
double penalty_by_definition(const Network<double>& net, const MatD& x) {
  const double h = 1e-6;
  double p = 0;
  const Eigen::Index K = net.output_dim(0);
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    for (Eigen::Index k = 0; k < K; ++k) {
      double sq = 0;
      for (Eigen::Index c = 0; c < x.cols(); ++c) {
        MatD up = x.row(r), down = x.row(r);
        up(0, c) += h;
        down(0, c) -= h;
        const double d = (net.predict(0, up)(0, k) - net.predict(0, down)(0, k)) / (2 * h);
        sq += d * d;
      }
      p += (std::sqrt(sq) - 1) * (std::sqrt(sq) - 1);
    }
  return p / static_cast<double>(x.rows() * K);
}

TEST(GradientPenalty, ValueIsTheMeanSquaredDistanceOfEachOutputsGradientNormFromOne) {
  for (Activation act : {Activation::kTanh, Activation::kElu}) {
    Network<double> net(penalty_arch(act, 2), 4);
    const MatD x = penalty_inputs();
    GradientPenalty<double> gp;
    const double p = gp.evaluate(net, 0, x, 1.0, false);
    EXPECT_NEAR(p, penalty_by_definition(net, x), 1e-7) << to_string(act);
    EXPECT_GT(p, 0.01);  // not trivially at the constraint
    EXPECT_EQ(gp.input_gradients().rows(), 14);
  }
}

TEST(GradientPenalty, ParameterGradientMatchesFiniteDifferencesOfThePenalty) {
  for (Activation act : {Activation::kTanh, Activation::kElu, Activation::kRelu}) {
    Network<double> net(penalty_arch(act, 3), 9);
    const MatD x = penalty_inputs();
    GradientPenalty<double> gp(1e-6);
    const double weight = 2.5;
    net.zero_grad();
    gp.evaluate(net, 0, x, weight, true);
    const Vector<double> analytic = net.grads();
    EXPECT_GT(analytic.norm(), 1e-3);
    auto f = [&] { return weight * gp.evaluate(net, 0, x, 1.0, false); };
    testing::expect_gradient(f, net.params().data(), analytic.data(), net.num_params(),
                             std::string(to_string(act)), 1e-5);
  }
}

TEST(GradientPenalty, AddsToTheGradientsAlreadyThere) {
  Network<double> net(penalty_arch(Activation::kElu, 2), 5);
  const MatD x = penalty_inputs();
  GradientPenalty<double> gp;
  net.zero_grad();
  gp.evaluate(net, 0, x, 1.0, true);
  const Vector<double> alone = net.grads();
  Vector<double> before(net.num_params());
  for (Eigen::Index i = 0; i < before.size(); ++i) before[i] = 0.01 * static_cast<double>(i);
  net.grads() = before;
  gp.evaluate(net, 0, x, 1.0, false);
  EXPECT_TRUE(net.grads() == before);  // the value alone leaves the gradients untouched
  gp.evaluate(net, 0, x, 3.0, true);
  EXPECT_LT((net.grads() - (before + 3.0 * alone)).norm(), 1e-12 * (1 + before.norm()));
}

// Training networks are float: at the default step the estimate stays within 1% of the double
// network's exact-step gradient.
TEST(GradientPenalty, FloatAtTheDefaultStepIsCloseToTheDoubleGradient) {
  Network<double> nd(penalty_arch(Activation::kElu, 2), 6);
  Network<float> nf(penalty_arch(Activation::kElu, 2), 6);
  const MatD x = penalty_inputs();
  const RowMatrix<float> xf = x.cast<float>();
  GradientPenalty<double> gd(1e-6);
  GradientPenalty<float> gf;
  nd.zero_grad();
  nf.zero_grad();
  const double pd = gd.evaluate(nd, 0, x, 1.0, true);
  const double pf = gf.evaluate(nf, 0, xf, 1.0, true);
  EXPECT_NEAR(pf, pd, 1e-5 * (1 + pd));
  const Vector<double> diff = nf.grads().cast<double>() - nd.grads();
  EXPECT_LT(diff.norm(), 0.01 * nd.grads().norm());
}

TEST(GradientPenalty, RefusesAPartThatDoesNotReadTheInputAloneAndWrongWidths) {
  Architecture a;
  a.input_dim = 3;
  a.parts.push_back(mlp_part("trunk", {4}, 4));
  a.parts.push_back(mlp_part("head", {}, 2, Activation::kTanh, 1.0, "trunk"));
  Network<double> net(a, 1);
  GradientPenalty<double> gp;
  const MatD x = penalty_inputs();
  EXPECT_THROW(gp.evaluate(net, 1, x, 1.0, true), Error);
  EXPECT_NO_THROW(gp.evaluate(net, 0, x, 1.0, true));
  EXPECT_THROW(gp.evaluate(net, 0, MatD::Zero(2, 4), 1.0, true), Error);
  EXPECT_THROW(GradientPenalty<double>(0.0), Error);
}

}  // namespace
}  // namespace batchirl::nn
