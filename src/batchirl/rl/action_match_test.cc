#include "batchirl/rl/action_match.h"

#include <gtest/gtest.h>

#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/eval/collect.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl {
namespace {

using LeanPolicy = test_util::LeanCartPolePolicy;

// Scores given per observation: row i of the data gets scores[obs(i, 0)].
class TablePolicy : public Policy {
 public:
  explicit TablePolicy(std::vector<std::vector<float>> scores) : scores_(std::move(scores)) {}
  int num_actions() const override { return static_cast<int>(scores_.front().size()); }
  int obs_dim() const override { return 1; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.resize(obs.rows(), num_actions());
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const auto& s = scores_.at(static_cast<std::size_t>(obs(i, 0)));
      for (int a = 0; a < num_actions(); ++a) probs(i, a) = s[static_cast<std::size_t>(a)];
    }
  }
  std::string name() const override { return "table"; }

 private:
  std::vector<std::vector<float>> scores_;
};

// One episode over 1-d observations obs[i] with demonstrated actions actions[i].
Dataset data_of(const std::vector<float>& obs, const std::vector<int32_t>& actions,
                int num_actions) {
  Dataset ds;
  ds.num_actions = num_actions;
  Episode ep;
  ep.observations.resize(static_cast<Eigen::Index>(obs.size()), 1);
  for (std::size_t i = 0; i < obs.size(); ++i)
    ep.observations(static_cast<Eigen::Index>(i), 0) = obs[i];
  ep.next_observations = ep.observations;
  ep.actions = actions;
  ep.rewards.assign(obs.size(), 0.0);
  ep.truncated = true;
  ds.append_episode(ep);
  return ds;
}

TEST(ActionMatchTest, StrictScoresCountRanks) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 2;
  Dataset lean = collect_episodes(*env, LeanPolicy(), s);
  EXPECT_EQ(top_k_match(LeanPolicy(), lean, 1), 1.0);
  EXPECT_DOUBLE_EQ(top1_accuracy(LeanPolicy(), lean), 1.0);
  // Always the other action: no credit.
  const TablePolicy order({{0.1f, 0.2f, 0.7f}});
  const Dataset d = data_of({0, 0, 0, 0}, {2, 1, 0, 1}, 3);
  EXPECT_EQ(top_k_match(order, d, 1), 0.25);  // only action 2 is top-1
  EXPECT_EQ(top_k_match(order, d, 2), 0.75);  // actions 2 and 1
  EXPECT_THROW(top_k_match(LeanPolicy(), lean, 0), Error);
}

TEST(ActionMatchTest, UniformScoresGetKOverActionsExactly) {
  // Any demonstrated actions: every transition is a 3-way tie, credit k/3.
  const TablePolicy uniform({{1.0f, 1.0f, 1.0f}});
  for (const std::vector<int32_t>& actions :
       {std::vector<int32_t>{0, 0, 0, 0, 0, 0, 0}, {2, 1, 0, 2, 2, 1, 0}, {1}}) {
    const Dataset d = data_of(std::vector<float>(actions.size(), 0.0f), actions, 3);
    EXPECT_EQ(top_k_match(uniform, d, 1), 1.0 / 3.0);
    EXPECT_EQ(top_k_match(uniform, d, 2), 2.0 / 3.0);
    EXPECT_FALSE(top_k_match(uniform, d, 3).has_value());
  }
  // The library's uniform random policy on CartPole: top-1 is 1/2, not the share of action 0.
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 2;
  const Dataset lean = collect_episodes(*env, LeanPolicy(), s);
  EXPECT_EQ(top_k_match(RandomPolicy(4, 2), lean, 1), 0.5);
}

TEST(ActionMatchTest, TiedBestActionsShareTheCredit) {
  // Actions 0 and 1 tie for the best score, action 2 is last.
  const TablePolicy two_best({{0.4f, 0.4f, 0.2f}, {0.2f, 0.4f, 0.4f}});
  EXPECT_EQ(top_k_match(two_best, data_of({0, 0}, {0, 0}, 3), 1), 0.5);
  EXPECT_EQ(top_k_match(two_best, data_of({0, 0}, {1, 1}, 3), 1), 0.5);
  EXPECT_EQ(top_k_match(two_best, data_of({0}, {2}, 3), 1), 0.0);
  EXPECT_EQ(top_k_match(two_best, data_of({0, 0}, {0, 1}, 3), 2), 1.0);
  EXPECT_EQ(top_k_match(two_best, data_of({0}, {2}, 3), 2), 0.0);
  // Mixed: a tie (1/2), a strict hit (1), a tie below a strict best at k = 2 (1/2), a miss (0).
  const TablePolicy mixed({{0.4f, 0.4f, 0.2f}, {0.5f, 0.3f, 0.2f}, {0.5f, 0.25f, 0.25f}});
  const Dataset d = data_of({0, 1, 2, 1}, {1, 0, 2, 2}, 3);
  EXPECT_DOUBLE_EQ(top_k_match(mixed, d, 1).value(), (0.5 + 1 + 0 + 0) / 4);
  EXPECT_DOUBLE_EQ(top_k_match(mixed, d, 2).value(), (1 + 1 + 0.5 + 0) / 4);
}

TEST(ActionMatchTest, UndefinedWhenKCoversEveryAction) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 1;
  const Dataset lean = collect_episodes(*env, LeanPolicy(), s);
  EXPECT_TRUE(top_k_match(LeanPolicy(), lean, 1).has_value());
  EXPECT_FALSE(top_k_match(LeanPolicy(), lean, 2).has_value());  // top-2 of 2 actions
  EXPECT_FALSE(top_k_match(LeanPolicy(), lean, 3).has_value());
  // One action: even top-1 is undefined; top1_accuracy's number for comparing policies is 1.
  const TablePolicy only(std::vector<std::vector<float>>{{0.3f}});
  const Dataset one = data_of({0, 0}, {0, 0}, 1);
  EXPECT_FALSE(top_k_match(only, one, 1).has_value());
  EXPECT_EQ(top1_accuracy(only, one), 1.0);
  // The checks still apply when the answer is undefined.
  EXPECT_THROW(top_k_match(LeanPolicy(), lean, 0), Error);
  EXPECT_THROW(top_k_match(only, lean, 3), Error);  // does not fit
}

}  // namespace
}  // namespace batchirl
