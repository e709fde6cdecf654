// End to end on a task with a known reward (issue 9): batch IRL, from expert demonstrations
// alone, must recover a reward that puts its weight on what the expert does, and that reward must
// teach the task to an online learner that never sees the true one, where a zero reward does not.
// The real pieces throughout: collect_episodes, split_episodes, LSTD-μ, μ_E, the uniform contrast,
// run_batch_al with the noise rule, and reward transfer.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <memory>

#include "batchirl/data/split.h"
#include "batchirl/env/test_envs.h"
#include "batchirl/eval/collect.h"
#include "batchirl/eval/transfer.h"
#include "batchirl/irl/batch_al.h"
#include "batchirl/irl/feature_expectations.h"
#include "batchirl/irl/lstd_mu.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl {
namespace {

using test_util::LineEnv;
constexpr int kCells = LineEnv::kCells;

// The cell of a one-hot observation; −1 off the line (all zeros).
int cell_of(const RowMatrixF& obs, Eigen::Index row) {
  for (int c = 0; c < kCells; ++c)
    if (obs(row, c) > 0.5f) return c;
  return -1;
}

// Tabular φ(s,a) = onehot(cell) ⊗ onehot(a): entry 2·cell + a. Any reward of the line is wᵀφ.
class CellActionFeatures : public FeatureMap {
 public:
  static constexpr int index(int cell, int action) { return 2 * cell + action; }
  int dim() const override { return 2 * kCells; }
  int num_actions() const override { return 2; }
  int obs_dim() const override { return kCells; }
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override {
    out.setZero(obs.rows(), dim());
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const int c = cell_of(obs, i);
      if (c >= 0) out(i, index(c, actions[static_cast<std::size_t>(i)])) = 1.0;
    }
  }
  std::string name() const override { return "cell_action"; }
};

// Right in cells ≤ 5, left in cell 6: walks to the goal and oscillates between 5 and 6, return
// 18 (the best there is).
class OscillatingExpert : public Policy {
 public:
  int num_actions() const override { return 2; }
  int obs_dim() const override { return kCells; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.setZero(obs.rows(), 2);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) probs(i, cell_of(obs, i) <= 5 ? 1 : 0) = 1;
  }
  std::string name() const override { return "oscillating"; }
};

constexpr double kGamma = 0.9;
// The (cell, action) pairs the expert visits: right in 3, 4 and 5, left in 6.
constexpr std::array<int, 4> kExpertPairs = {
    CellActionFeatures::index(3, 1), CellActionFeatures::index(4, 1),
    CellActionFeatures::index(5, 1), CellActionFeatures::index(6, 0)};
bool expert_pair(int j) {
  return std::find(kExpertPairs.begin(), kExpertPairs.end(), j) != kExpertPairs.end();
}

// Demonstrations, the μ-model and the loop's problem, built as the methods build them.
struct Recovery {
  LineEnv env;
  std::shared_ptr<const OscillatingExpert> expert = std::make_shared<OscillatingExpert>();
  std::shared_ptr<const CellActionFeatures> phi = std::make_shared<CellActionFeatures>();
  Dataset data;
  Split split;
  std::unique_ptr<irl::LstdMuEstimator> estimator;
  Eigen::VectorXd mu_pi0;  // (1−γ)·μ of the expert as π0, from LSTD-μ on the batch
  BatchAlProblem problem;

  explicit Recovery(irl::ExpertMuMode mode = irl::ExpertMuMode::kEmpiricalBootstrapped) {
    RolloutSettings r;
    r.episodes = 6;
    data = collect_episodes(env, *expert, r);
    split = split_episodes(data, {.train_fraction = 0.5, .seed = 1});
    irl::LstdMuSettings lstd;
    lstd.gamma = kGamma;
    estimator =
        std::make_unique<irl::LstdMuEstimator>(split.train, split.validation, phi, nullptr, lstd);
    // (1−γ)·μ lies in [0,1]^d for φ ∈ {0,1}^d, as the methods scale it.
    const double scale = 1.0 - kGamma;
    mu_pi0 = scale * estimator->estimate(*expert);
    // By default μ_E's truncation tail is bootstrapped through the expert's μ-model (the
    // pipeline's default), so that μ_E and every μ^π share the infinite-horizon meaning.
    problem.expert_episodes =
        scale * irl::episode_feature_sums(data, *phi, {kGamma, mode}, &estimator->last_model(),
                                          expert.get());
    problem.mu_expert = problem.expert_episodes.colwise().mean().transpose();
    const RandomPolicy uniform(kCells, 2);
    problem.contrasts = {{"uniform", scale * estimator->estimate(uniform)}};
  }

  // π0 = the expert: its μ is the one computed above, and no MDP solve may be needed.
  BatchAlStages stages() {
    BatchAlStages s;
    s.estimate_mu = [this](const Policy& p, int i) -> Eigen::VectorXd {
      if (i == 0) return mu_pi0;
      return (1.0 - kGamma) * estimator->estimate(p);
    };
    s.solve_mdp = [this](const Eigen::VectorXd&, int i) -> std::shared_ptr<const Policy> {
      ADD_FAILURE() << "the loop asked for an MDP solve at iteration " << i;
      return expert;
    };
    s.validation_accuracy = [this](const Policy& p) { return top1_accuracy(p, split.validation); };
    return s;
  }
};

// Small enough for a fraction of a second per run. Measured over DQN seeds 1–64: the recovered w
// reaches 18 on all 64; the zero reward reaches 18 on 9, 9 on 13, 2 on 3 and 0 on the rest.
TransferSettings line_transfer(uint64_t seed) {
  TransferSettings t;
  t.dqn.hidden = {32, 32};
  t.dqn.lr = 1e-3;
  t.dqn.max_steps = 3000;
  t.dqn.learning_starts = 300;
  t.dqn.eps_fraction = 0.3;
  t.dqn.eval_every = 500;
  t.dqn.eval_episodes = 3;
  t.dqn.seed = seed;
  t.dqn.quiet = true;
  t.eval.episodes = 5;
  t.eval.seed = 11;
  return t;
}

TEST(RewardRecovery, LineEnvPaysOnlyInTheGoalCells) {
  LineEnv env;
  RolloutSettings r;
  r.episodes = 2;
  const Dataset demo = collect_episodes(env, OscillatingExpert(), r);
  EXPECT_EQ(demo.episode_returns(), (std::vector<double>{18.0, 18.0}));
  EXPECT_EQ(demo.episode_length(0), 20);
  EXPECT_EQ(demo.truncated.back(), 1);
  // Walking on in either direction falls off after 4 steps; only the goal cells pay.
  r.episodes = 1;
  for (int a : {0, 1}) {
    const Dataset fall = collect_episodes(env, test_util::ConstantPolicy(kCells, 2, a), r);
    EXPECT_EQ(fall.episode_length(0), 4) << a;
    EXPECT_EQ(fall.terminated.back(), 1) << a;
    EXPECT_EQ(fall.episode_return(0), a == 1 ? 2.0 : 0.0) << a;
  }
}

// The noise rule with the uniform contrast, π0 = the expert: π0 is matched at once (gap ≈ 0.006
// against τ ≈ 0.057, the contrast part: the identical expert episodes give no bootstrap spread),
// and w separates the expert from chance instead of fitting the gap.
Eigen::VectorXd recovered_w() {
  Recovery rec;
  BatchAlSettings al;
  al.min_iterations = 0;  // π0 is the expert: matched at once, nothing to solve
  const BatchAlResult r = run_batch_al(rec.problem, rec.expert, rec.stages(), al);
  EXPECT_EQ(r.history.size(), 1u);
  EXPECT_TRUE(r.history[0].matched) << "gap " << r.history[0].gap << ", tau " << r.tolerance;
  EXPECT_EQ(r.stop_reason, "matched");
  EXPECT_EQ(r.chosen, 0);
  EXPECT_EQ(r.final_policy, rec.expert);
  return r.w;
}

TEST(RewardRecovery, NoiseRuleRecoversTheExpertsReward) {
  const Eigen::VectorXd w = recovered_w();
  EXPECT_NEAR(w.norm(), 1.0, 1e-9);
  // Positive on every pair the expert visits and zero elsewhere: the batch says nothing of the
  // other pairs, so LSTD-μ gives both μ_E and the uniform's μ nothing there.
  for (int j = 0; j < w.size(); ++j) {
    if (expert_pair(j)) {
      EXPECT_GT(w[j], 0.01) << j;
    } else {
      EXPECT_NEAR(w[j], 0.0, 1e-9) << j;
    }
  }
  // Most of it on the goal cells, where the expert spends its discounted time.
  EXPECT_GT(w[CellActionFeatures::index(5, 1)], 0.5);
  EXPECT_GT(w[CellActionFeatures::index(6, 0)], 0.5);
}

// Every DQN seed reaches the expert's return on the recovered reward. The zero reward's greedy
// policy is whatever its Q-network happens to rank first, so it reaches the goal only by chance
// (some seeds do): it is compared on the mean over the same seeds.
TEST(RewardRecovery, RecoveredRewardTransfersAndZeroDoesNot) {
  LineEnv env;
  const OscillatingExpert expert;
  const Eigen::VectorXd w = recovered_w();
  const auto phi = std::make_shared<CellActionFeatures>();
  const auto constant = std::make_shared<ConstantFeatures>(kCells, 2);
  double learned_sum = 0, zero_sum = 0;
  constexpr int kSeeds = 8;
  for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const TransferSettings t = line_transfer(seed);
    const TransferResult learned = transfer(env, phi, w, &expert, t);
    const TransferResult zero = transfer(env, constant, Eigen::VectorXd::Zero(1), &expert, t);
    ASSERT_TRUE(learned.eval.expert.has_value());
    EXPECT_EQ(learned.eval.expert->mean, 18.0);
    EXPECT_GE(learned.eval.policy.mean, 17.0) << "seed " << seed;
    learned_sum += learned.eval.policy.mean;
    zero_sum += zero.eval.policy.mean;
  }
  EXPECT_LT(zero_sum / kSeeds, 9.0) << "half the expert's return";
  EXPECT_GT((learned_sum - zero_sum) / kSeeds, 9.0);
}

// The thesis rule on the same demonstrations without the contrast, with μ_E by the plain
// definition (the sum stops at T = 20): π0's gap is then mostly μ_E's missing tail, under the
// margin 0.1, so the loop stops at π0 with w = (μ_E − μ^π0)/‖·‖ fitted to that bias. It points
// *away* from the goal, the opposite of the recovered w, and teaches the learner to avoid it.
// (With the bootstrapped μ_E the gap is LSTD-μ's ridge shrinkage, which in this tabular case
// points along μ itself: the thesis rule's w is then the recovered one, cos ≈ 0.9995.)
TEST(RewardRecovery, ThesisRuleAtAMatchingPi0FitsMuEsTruncation) {
  Recovery rec(irl::ExpertMuMode::kEmpirical);
  BatchAlSettings al;
  al.stop_rule = StopRule::kThesis;
  al.contrast = Contrast::kNone;
  rec.problem.contrasts.clear();
  const BatchAlResult r = run_batch_al(rec.problem, rec.expert, rec.stages(), al);
  ASSERT_EQ(r.history.size(), 1u);
  EXPECT_EQ(r.stop_reason, "margin");
  EXPECT_LE(r.history[0].margin, al.margin_tolerance);
  EXPECT_LT(r.w[CellActionFeatures::index(5, 1)], -0.5);
  EXPECT_LT(r.w[CellActionFeatures::index(6, 0)], -0.5);
  EXPECT_LT(r.w.dot(recovered_w()), -0.5);
  const OscillatingExpert expert;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const TransferResult t = transfer(rec.env, rec.phi, r.w, &expert, line_transfer(seed));
    EXPECT_LT(t.eval.policy.mean, 17.0) << "seed " << seed;
  }
}

}  // namespace
}  // namespace batchirl
