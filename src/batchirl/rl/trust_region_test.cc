#include "batchirl/rl/trust_region.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

namespace batchirl::rl {
namespace {

// A random SPD system of size 6: CG is exact in at most n steps in exact arithmetic.
TEST(ConjugateGradient, SolvesAKnownSpdSystem) {
  Eigen::MatrixXd m(6, 6);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) m(i, j) = std::sin(1.0 + i * 7 + j * 3);
  const Eigen::MatrixXd a = m * m.transpose() + 0.5 * Eigen::MatrixXd::Identity(6, 6);
  Eigen::VectorXd x_true(6);
  x_true << 1, -2, 3, 0.5, -1, 2;
  const Eigen::VectorXd b = a * x_true;
  int products = 0;
  auto av = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    ++products;
    return a * v;
  };
  const ConjugateGradientResult r = conjugate_gradient(av, b, 10, 1e-20);
  EXPECT_LE(products, 10);
  EXPECT_LT((r.x - x_true).norm(), 1e-8) << r.x.transpose();
  EXPECT_EQ(r.iterations, products);
}

// Fewer iterations than the dimension on an ill-conditioned system leave a residual, and the
// early stop on the tolerance counts iterations honestly.
TEST(ConjugateGradient, StopsAtTheIterationCapAndAtTheTolerance) {
  Eigen::VectorXd d(5);
  d << 1, 10, 100, 1000, 10000;
  const Eigen::MatrixXd a = d.asDiagonal();
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(5);
  auto av = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return a * v; };
  const ConjugateGradientResult two = conjugate_gradient(av, b, 2);
  EXPECT_EQ(two.iterations, 2);
  EXPECT_GT((a * two.x - b).norm(), 1e-3);
  // A multiple of the identity is solved in one step; the loop then stops on the tolerance.
  auto id = [](const Eigen::VectorXd& v) -> Eigen::VectorXd { return 3 * v; };
  const ConjugateGradientResult one = conjugate_gradient(id, b, 10);
  EXPECT_EQ(one.iterations, 1);
  EXPECT_LT((one.x - b / 3).norm(), 1e-12);
}

// Objective −‖x − 1‖², KL = ‖x‖². The full step to x = 1 improves the objective most but has
// KL 1 > max_kl 0.3: rejected. Its half (KL 0.25) is accepted.
TEST(TrpoLineSearch, RejectsAStepViolatingKl) {
  auto objective = [](const Eigen::VectorXd& x) { return -(x.array() - 1).square().sum(); };
  auto kl = [](const Eigen::VectorXd& x) { return x.squaredNorm(); };
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(1);
  const Eigen::VectorXd step = Eigen::VectorXd::Ones(1);
  LineSearchSettings s;
  s.max_kl = 0.3;
  const LineSearchResult r = backtracking_line_search(objective, kl, x0, objective(x0), step,
                                                      /*expected_improve_rate=*/2.0, s);
  ASSERT_TRUE(r.accepted);
  EXPECT_DOUBLE_EQ(r.step_fraction, 0.5);
  EXPECT_DOUBLE_EQ(r.x[0], 0.5);
  EXPECT_DOUBLE_EQ(r.kl, 0.25);
  EXPECT_DOUBLE_EQ(r.improvement, 0.75);
  // With a trust region smaller than every tried point's KL nothing is accepted.
  s.max_kl = 1e-9;
  const LineSearchResult none =
      backtracking_line_search(objective, kl, x0, objective(x0), step, 2.0, s);
  EXPECT_FALSE(none.accepted);
  EXPECT_EQ(none.x, x0);
  EXPECT_EQ(none.evaluations, s.max_backtracks);
}

// A step that lowers the objective, or improves it far less than predicted, is not taken.
TEST(TrpoLineSearch, RejectsNoImprovementAndPoorRatio) {
  auto kl = [](const Eigen::VectorXd&) { return 0.0; };
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(1);
  const Eigen::VectorXd step = Eigen::VectorXd::Ones(1);
  auto worse = [](const Eigen::VectorXd& x) { return -x[0]; };
  EXPECT_FALSE(backtracking_line_search(worse, kl, x0, 0.0, step, 1.0).accepted);
  // Improvement 1e-3·f against a predicted 1·f: ratio 1e-3 < 0.1 at every fraction.
  auto tiny = [](const Eigen::VectorXd& x) { return 1e-3 * x[0]; };
  EXPECT_FALSE(backtracking_line_search(tiny, kl, x0, 0.0, step, 1.0).accepted);
  // The same with a truthful prediction is accepted at the full step.
  const LineSearchResult ok = backtracking_line_search(tiny, kl, x0, 0.0, step, 1e-3);
  EXPECT_TRUE(ok.accepted);
  EXPECT_DOUBLE_EQ(ok.step_fraction, 1.0);
}

}  // namespace
}  // namespace batchirl::rl
