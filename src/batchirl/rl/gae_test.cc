#include "batchirl/rl/gae.h"

#include <gtest/gtest.h>

#include <vector>

#include "batchirl/core/error.h"

namespace batchirl::rl {
namespace {

// Three steps worked by hand with γ = 0.5, λ = 0.5 (γλ = 0.25):
//   V = (1, 2, 3), r = (1, 0, 2), bootstrap V(s_3) = 4
//   δ_2 = 2 + 0.5·4 − 3 = 1;  δ_1 = 0 + 0.5·3 − 2 = −0.5;  δ_0 = 1 + 0.5·2 − 1 = 1
//   A_2 = 1;  A_1 = −0.5 + 0.25·1 = −0.25;  A_0 = 1 + 0.25·(−0.25) = 0.9375
TEST(Gae, MatchesAHandComputation) {
  const std::vector<double> r{1, 0, 2}, v{1, 2, 3};
  std::vector<double> adv(3), ret(3);
  gae(r, v, 4.0, 0.5, 0.5, adv, ret);
  EXPECT_DOUBLE_EQ(adv[2], 1.0);
  EXPECT_DOUBLE_EQ(adv[1], -0.25);
  EXPECT_DOUBLE_EQ(adv[0], 0.9375);
  EXPECT_DOUBLE_EQ(ret[0], 1.9375);
  EXPECT_DOUBLE_EQ(ret[1], 1.75);
  EXPECT_DOUBLE_EQ(ret[2], 4.0);
}

// λ = 1 gives the discounted Monte-Carlo return minus V; λ = 0 the one-step TD error.
TEST(Gae, LambdaOneIsMonteCarloAndZeroIsTd) {
  const std::vector<double> r{1, 2, 3}, v{0.5, -1, 2};
  const double g = 0.9;
  std::vector<double> adv(3), ret(3);
  gae(r, v, 0.0, g, 1.0, adv, ret);  // terminated: bootstrap 0
  EXPECT_NEAR(ret[0], 1 + g * 2 + g * g * 3, 1e-12);
  EXPECT_NEAR(ret[1], 2 + g * 3, 1e-12);
  EXPECT_NEAR(adv[2], 3 - 2, 1e-12);
  gae(r, v, 7.0, g, 0.0, adv, ret);
  EXPECT_NEAR(adv[0], 1 + g * -1 - 0.5, 1e-12);
  EXPECT_NEAR(adv[1], 2 + g * 2 + 1, 1e-12);
  EXPECT_NEAR(adv[2], 3 + g * 7 - 2, 1e-12);
}

TEST(Gae, RejectsMismatchedLengths) {
  const std::vector<double> r{1, 2}, v{1};
  std::vector<double> adv(2), ret(2);
  EXPECT_THROW(gae(r, v, 0, 0.9, 0.9, adv, ret), Error);
}

}  // namespace
}  // namespace batchirl::rl
