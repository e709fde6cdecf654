#include "batchirl/rl/q_policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <numeric>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/rl/dqn_test_util.h"

namespace batchirl::rl {
namespace {

using test_util::same_bits;
using test_util::TablePolicy;
using test_util::temp_path;

TEST(QPolicy, SavedModelLoadsBitIdentically) {
  auto spec = env_spec("MountainCar-v0");
  nn::Network<float> net(q_architecture(2, 3, {8, 8}), 7);
  QPolicy p(net, box_normalizer(spec));
  const auto path = temp_path("q.h5");
  p.save(path, "{\"note\": 1}");
  auto q = QPolicy::load(path);
  EXPECT_TRUE(same_bits(p.network().params(), q->network().params()));
  ASSERT_TRUE(q->normalizer().has_value());
  EXPECT_EQ(q->normalizer()->mean, p.normalizer()->mean);
  EXPECT_EQ(q->normalizer()->std, p.normalizer()->std);
  RowMatrixF obs(2, 2), a, b;
  obs << -0.5f, 0.01f, 0.3f, -0.06f;
  p.action_scores(obs, a);
  q->action_scores(obs, b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(q->num_actions(), 3);
  std::filesystem::remove(path);
}

TEST(QPolicy, BadModelFilesGiveErrors) {
  EXPECT_THROW(QPolicy::load(temp_path("missing.h5")), Error);
  const auto garbage = temp_path("garbage.h5");
  write_text_atomically(garbage, "not hdf5");
  EXPECT_THROW(QPolicy::load(garbage), Error);
  // A valid model file that is not a Q-network (two parts).
  nn::Architecture arch = q_architecture(2, 3, {4});
  arch.parts.push_back(nn::mlp_part("extra", {4}, 2));
  const auto two = temp_path("two.h5");
  nn::save_model(two, nn::Network<float>(arch, 1));
  try {
    QPolicy::load(two);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a Q-network"), std::string::npos) << e.what();
  }
  std::filesystem::remove(garbage);
  std::filesystem::remove(two);
}

// --- support constraint: a 4-armed bandit seen from 4 states --------------------------------

// Q(s, ·) = q for every s: all weights 0, the output bias (the last |A| parameters) = q.
std::shared_ptr<QPolicy> constant_q(const std::vector<float>& q) {
  nn::Network<float> net(q_architecture(1, static_cast<int>(q.size()), {4}), 1);
  net.params().setZero();
  net.params().tail(static_cast<Eigen::Index>(q.size())) =
      Eigen::Map<const Eigen::VectorXf>(q.data(), static_cast<Eigen::Index>(q.size()));
  return std::make_shared<QPolicy>(std::move(net), std::nullopt);
}

// Action 1 has the highest Q everywhere; action 2 the second highest.
const std::vector<float> kQ{1.0f, 5.0f, 3.0f, 0.0f};

std::shared_ptr<TablePolicy> bandit_behavior() {
  RowMatrixF t(4, 4);
  t << 0.5f, 0.05f, 0.4f, 0.05f,   // state 0: 0 and 2 supported at 0.3 — not the top-Q action
      0.1f, 0.6f, 0.2f, 0.1f,      // state 1: 1 and 2 (0.2 ≥ 0.3 · 0.6)
      0.25f, 0.25f, 0.25f, 0.25f,  // state 2: every action
      0.0f, 0.0f, 0.0f, 1.0f;      // state 3: only the lowest-Q action
  return std::make_shared<TablePolicy>(t);
}

RowMatrixF states(std::initializer_list<float> s) {
  RowMatrixF obs(static_cast<Eigen::Index>(s.size()), 1);
  Eigen::Index i = 0;
  for (float x : s) obs(i++, 0) = x;
  return obs;
}

std::vector<int> allowed(const RowMatrixF& penalty, Eigen::Index row) {
  std::vector<int> a;
  for (Eigen::Index j = 0; j < penalty.cols(); ++j) {
    EXPECT_TRUE(penalty(row, j) == 0.0f || penalty(row, j) == kUnsupportedPenalty);
    if (penalty(row, j) == 0.0f) a.push_back(static_cast<int>(j));
  }
  return a;
}

int greedy(const Policy& p, float state) {
  RowMatrixF probs;
  p.probabilities(states({state}), probs);
  EXPECT_FLOAT_EQ(probs.sum(), 1.0f);
  Eigen::Index best;
  EXPECT_EQ(probs.row(0).maxCoeff(&best), 1.0f);  // one-hot
  return static_cast<int>(best);
}

TEST(SupportConstraint, AllowedSetIsRelativeToTheMostProbableAction) {
  const auto behavior = bandit_behavior();
  RowMatrixF penalty;
  support_penalty(*behavior, states({0, 1, 2, 3}), 0.3, penalty);
  ASSERT_EQ(penalty.rows(), 4);
  ASSERT_EQ(penalty.cols(), 4);
  EXPECT_EQ(allowed(penalty, 0), (std::vector<int>{0, 2}));
  EXPECT_EQ(allowed(penalty, 1), (std::vector<int>{1, 2}));
  EXPECT_EQ(allowed(penalty, 2), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(allowed(penalty, 3), (std::vector<int>{3}));
}

TEST(SupportConstraint, MultiActionShareCountsStatesWithAChoice) {
  const auto behavior = bandit_behavior();
  // At 0.3 states 0, 1, 2 allow two or more actions, state 3 only one.
  EXPECT_DOUBLE_EQ(multi_action_share(*behavior, states({0, 1, 2, 3}), 0.3), 0.75);
  EXPECT_DOUBLE_EQ(multi_action_share(*behavior, states({3, 3}), 0.3), 0.0);
  // At 1.0 only the uniform state keeps a choice (a four-way tie).
  EXPECT_DOUBLE_EQ(multi_action_share(*behavior, states({0, 1, 2, 3}), 1.0), 0.25);
  EXPECT_DOUBLE_EQ(multi_action_share(*behavior, RowMatrixF(0, 1), 0.3), 0.0);
}

TEST(SupportConstraint, GreedyActionNeverLeavesTheSupport) {
  const auto q = constant_q(kQ);
  RowMatrixF qv;
  q->q_values(states({0, 3}), qv);
  for (int a = 0; a < 4; ++a) ASSERT_EQ(qv(1, a), kQ[a]);
  ASSERT_EQ(greedy(*q, 0), 1);  // unconstrained: the top-Q action everywhere
  const SupportConstrainedPolicy p(q, bandit_behavior(), 0.3);
  EXPECT_EQ(p.name(), "dqn+support");
  EXPECT_EQ(greedy(p, 0), 2);  // action 1 has the highest Q but is unsupported
  EXPECT_EQ(greedy(p, 1), 1);
  EXPECT_EQ(greedy(p, 2), 1);
  EXPECT_EQ(greedy(p, 3), 3);  // the only supported action, though it has the lowest Q
}

TEST(SupportConstraint, ActionScoresRankSupportedActionsFirstByQ) {
  const SupportConstrainedPolicy p(constant_q(kQ), bandit_behavior(), 0.3);
  RowMatrixF scores;
  p.action_scores(states({0, 3}), scores);
  // Supported actions keep their Q-values; the others sit below every supported one.
  EXPECT_EQ(scores(0, 0), 1.0f);
  EXPECT_EQ(scores(0, 2), 3.0f);
  EXPECT_LT(scores(0, 1), -1e8f);
  EXPECT_LT(scores(0, 3), -1e8f);
  auto ranking = [&](Eigen::Index row) {
    std::vector<int> order(4);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return scores(row, a) > scores(row, b); });
    return order;
  };
  EXPECT_EQ(ranking(0), (std::vector<int>{2, 0, 1, 3}));  // top-2 = the support, by Q
  EXPECT_EQ(ranking(1)[0], 3);
}

TEST(SupportConstraint, ThresholdEdgeCases) {
  RowMatrixF t(3, 4);
  t << 0.4f, 0.4f, 0.1f, 0.1f,   // a tie for the most probable action
      0.5f, 0.25f, 0.0f, 0.25f,  // 0.25 is exactly half of the top probability
      0.7f, 0.2f, 0.1f, 0.0f;    // action 3 never taken
  const TablePolicy behavior(t);
  const RowMatrixF obs = states({0, 1, 2});
  RowMatrixF penalty;
  // t = 1: only the most probable actions, all of them when tied.
  support_penalty(behavior, obs, 1.0, penalty);
  EXPECT_EQ(allowed(penalty, 0), (std::vector<int>{0, 1}));
  EXPECT_EQ(allowed(penalty, 1), (std::vector<int>{0}));
  EXPECT_EQ(allowed(penalty, 2), (std::vector<int>{0}));
  // The bound is inclusive: π_b(a) = t · max counts as supported.
  support_penalty(behavior, obs, 0.5, penalty);
  EXPECT_EQ(allowed(penalty, 1), (std::vector<int>{0, 1, 3}));
  // A tiny t admits every action the behaviour model ever takes, never one it does not.
  support_penalty(behavior, obs, 1e-6, penalty);
  EXPECT_EQ(allowed(penalty, 1), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(allowed(penalty, 2), (std::vector<int>{0, 1, 2}));
  // Between tied supported actions the greedy choice goes to the lower index.
  const SupportConstrainedPolicy tied(constant_q({2.0f, 2.0f, 9.0f, 9.0f}),
                                      std::make_shared<TablePolicy>(t), 1.0);
  EXPECT_EQ(greedy(tied, 0), 0);
  // The policy accepts only 0 < t ≤ 1 and a behaviour model of the same shape.
  const auto q = constant_q(kQ);
  const auto b = bandit_behavior();
  EXPECT_NO_THROW(SupportConstrainedPolicy(q, b, 1.0));
  EXPECT_THROW(SupportConstrainedPolicy(q, b, 0.0), Error);
  EXPECT_THROW(SupportConstrainedPolicy(q, b, -0.1), Error);
  EXPECT_THROW(SupportConstrainedPolicy(q, b, 1.5), Error);
  EXPECT_THROW(SupportConstrainedPolicy(q, nullptr, 0.3), Error);
  EXPECT_THROW(SupportConstrainedPolicy(constant_q({1.0f, 2.0f}), b, 0.3), Error);
}

}  // namespace
}  // namespace batchirl::rl
