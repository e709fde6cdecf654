#include "batchirl/rl/policy.h"

#include <gtest/gtest.h>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

TEST(PolicyTest, ArgmaxTakesLowestIndexOnTies) {
  std::vector<float> v{0.2f, 0.5f, 0.5f, 0.1f};
  EXPECT_EQ(argmax(v), 1);
}

TEST(PolicyTest, SampleIndexFollowsProbabilities) {
  Pcg64 rng(5);
  std::vector<float> p{0.1f, 0.0f, 0.9f};
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 10000; ++i) ++counts[sample_index(p, rng)];
  EXPECT_EQ(counts[1], 0);
  EXPECT_NEAR(counts[0], 1000, 120);
  EXPECT_NEAR(counts[2], 9000, 120);
}

TEST(PolicyTest, RandomPolicyIsUniform) {
  RandomPolicy pi(4, 2);
  RowMatrixF obs = RowMatrixF::Zero(3, 4), probs;
  pi.probabilities(obs, probs);
  ASSERT_EQ(probs.rows(), 3);
  ASSERT_EQ(probs.cols(), 2);
  EXPECT_FLOAT_EQ(probs(2, 1), 0.5f);
}

// A fixed policy for mixture tests: always prefers one action.
class FixedPolicy : public Policy {
 public:
  explicit FixedPolicy(int a) : a_(a) {}
  int num_actions() const override { return 3; }
  int obs_dim() const override { return 1; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.setZero(obs.rows(), 3);
    probs.col(a_).setOnes();
  }
  std::string name() const override { return "fixed"; }

 private:
  int a_;
};

TEST(PolicyTest, MixtureAveragesComponentsWithNormalisedWeights) {
  MixturePolicy mix({std::make_shared<FixedPolicy>(0), std::make_shared<FixedPolicy>(2)},
                    {1.0, 3.0});
  RowMatrixF obs = RowMatrixF::Zero(2, 1), probs;
  mix.probabilities(obs, probs);
  EXPECT_FLOAT_EQ(probs(0, 0), 0.25f);
  EXPECT_FLOAT_EQ(probs(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(probs(1, 2), 0.75f);
}

TEST(PolicyTest, MixtureRejectsBadWeights) {
  auto p = std::make_shared<FixedPolicy>(0);
  EXPECT_THROW(MixturePolicy({p}, {1.0, 2.0}), Error);
  EXPECT_THROW(MixturePolicy({p}, {-1.0}), Error);
  EXPECT_THROW(MixturePolicy({p}, {0.0}), Error);
  EXPECT_THROW(MixturePolicy({}, {}), Error);
}

}  // namespace
}  // namespace batchirl
