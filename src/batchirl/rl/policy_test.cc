#include "batchirl/rl/policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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

// The default act() is the rollout rule (argmax / sample_index), so existing discrete policies
// act and give log-probabilities with no code of their own.
TEST(PolicyTest, DiscreteDefaultsActAndLogProbFromProbabilities) {
  MixturePolicy mix({std::make_shared<FixedPolicy>(0), std::make_shared<FixedPolicy>(2)},
                    {1.0, 3.0});
  EXPECT_EQ(mix.action_space(), ActionSpace::discrete(3));
  EXPECT_EQ(RandomPolicy(4, 2).action_space(), ActionSpace::discrete(2));
  RowMatrixF obs = RowMatrixF::Zero(4, 1), probs;
  ActionBatch a;
  mix.act(obs, nullptr, a);
  EXPECT_EQ(a.kind, ActionKind::kDiscrete);
  EXPECT_EQ(a.indices, (std::vector<int32_t>{2, 2, 2, 2}));
  // Sampled: the same draws as sample_index on each row with one generator.
  Pcg64 rng(9), twin(9);
  mix.act(obs, &rng, a);
  mix.probabilities(obs, probs);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(a.indices[i], sample_index({probs.row(i).data(), 3}, twin)) << i;
  }
  std::vector<double> lp;
  mix.log_prob(obs, ActionBatch{ActionKind::kDiscrete, {0, 1, 2, 2}, {}}, lp);
  ASSERT_EQ(lp.size(), 4u);
  EXPECT_DOUBLE_EQ(lp[0], std::log(0.25));
  EXPECT_EQ(lp[1], -std::numeric_limits<double>::infinity());
  EXPECT_DOUBLE_EQ(lp[2], std::log(0.75));
  // Wrong count, kind or range.
  auto error_of = [&](const ActionBatch& b) {
    try {
      mix.log_prob(obs, b, lp);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of({ActionKind::kDiscrete, {0, 1}, {}}),
            "mixture policy: log_prob: 2 actions for 4 observations");
  EXPECT_EQ(error_of({ActionKind::kDiscrete, {0, 1, 3, 0}, {}}),
            "mixture policy: log_prob: action 3 of row 2 is outside [0, 3)");
  EXPECT_EQ(error_of({ActionKind::kContinuous, {}, RowMatrixF::Zero(4, 1)}),
            "mixture policy: log_prob: got Box actions for the action space Discrete(3)");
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
