#include "batchirl/irl/scirl.h"

#include <gtest/gtest.h>

#include <memory>

#include "batchirl/core/error.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/irl/dsfn_test_util.h"

namespace batchirl::irl {
namespace {

using testing::Chain;
using testing::ChainPolicy;
using testing::TabularFeatures;

// One scalar state x; φ(s,a) = onehot(a) ⊗ [x, 1] (4 dims for 2 actions).
class LineFeatures : public FeatureMap {
 public:
  int dim() const override { return 4; }
  int num_actions() const override { return 2; }
  int obs_dim() const override { return 1; }
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override {
    out = RowMatrixD::Zero(obs.rows(), 4);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      out(i, 2 * actions[static_cast<std::size_t>(i)]) = obs(i, 0);
      out(i, 2 * actions[static_cast<std::size_t>(i)] + 1) = 1.0;
    }
  }
  std::string name() const override { return "line"; }
};

// One-step episodes that terminate: the expert picks action 1 iff x > 0, at the symmetric states
// x = ±0.2, ±0.3, ..., ±1.0. With termination μ(s,a) = φ(s,a) (up to the ridge).
Dataset line_data() {
  Dataset ds;
  ds.env_id = "Line";
  ds.num_actions = 2;
  ds.observations.resize(0, 1);
  ds.next_observations.resize(0, 1);
  for (int k = 2; k <= 10; ++k)
    for (double sign : {-1.0, 1.0}) {
      Episode ep;
      ep.observations = RowMatrixF::Constant(1, 1, static_cast<float>(sign * k / 10.0));
      ep.next_observations = RowMatrixF::Zero(1, 1);
      ep.actions = {sign > 0 ? 1 : 0};
      ep.rewards = {0.0};
      ep.terminated = true;
      ds.append_episode(ep);
    }
  return ds;
}

// Fresh states between the training ones (and closer to the boundary), with the expert's labels.
Dataset line_test_data() {
  Dataset ds = line_data().empty_like();
  for (int k = 1; k <= 19; ++k)
    for (double sign : {-1.0, 1.0}) {
      Episode ep;
      ep.observations = RowMatrixF::Constant(1, 1, static_cast<float>(sign * (k / 20.0 + 0.025)));
      ep.next_observations = RowMatrixF::Zero(1, 1);
      ep.actions = {sign > 0 ? 1 : 0};
      ep.rewards = {0.0};
      ep.terminated = true;
      ds.append_episode(ep);
    }
  return ds;
}

TEST(Scirl, SeparableLineTheClassifierReproducesTheExpert) {
  const Dataset data = line_data(), test = line_test_data();
  auto phi = std::make_shared<LineFeatures>();
  for (ScirlNonExpertMu mode : {ScirlNonExpertMu::kHeuristic, ScirlNonExpertMu::kLstd}) {
    ScirlSettings s;
    s.lstd.gamma = 0.9;
    s.non_expert_mu = mode;
    ScirlResult r = scirl(data, phi, nullptr, nullptr, s);  // every episode terminates
    EXPECT_EQ(r.samples, data.num_transitions());
    EXPECT_DOUBLE_EQ(top_k_match(*r.policy, data, 1).value(), 1.0) << enum_name(mode);
    EXPECT_DOUBLE_EQ(top_k_match(*r.policy, test, 1).value(), 1.0) << enum_name(mode);
    EXPECT_DOUBLE_EQ(r.train_match, 1.0);
    EXPECT_LT(r.classifier.objective, r.classifier.objectives[0]);
    EXPECT_DOUBLE_EQ(r.classifier.objectives[0], 1.0);  // J(0) = the margin
    // The decision rule's weights are ξw.
    EXPECT_LT((r.policy->weights() - r.expert_mu->xi() * r.w).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Scirl, FirstHeuristicStepIsAlongTheMeanExpertFeatureExpectation) {
  // With the heuristic every non-expert score is γ·wᵀμ_E + 1, so at w = 0 every sample violates
  // its margin and the subgradient is −(1−γ)·mean_i μ(s_i,a_i): w_1 = 1.5·m̄/‖m̄‖.
  const Dataset data = line_data();
  ScirlSettings s;
  s.lstd.gamma = 0.9;
  s.iterations = 1;
  ScirlResult r = scirl(data, std::make_shared<LineFeatures>(), nullptr, nullptr, s);
  ASSERT_EQ(r.classifier.iterations_run, 1);
  RowMatrixD expert = r.expert_mu->mu(data.observations, data.actions);
  const Eigen::VectorXd mbar = expert.colwise().mean().transpose();
  EXPECT_LT((r.w - 1.5 * mbar / mbar.norm()).cwiseAbs().maxCoeff(), 1e-12);
  // By hand: μ ≈ φ, so m̄ ≈ [−0.3, 0.5, 0.3, 0.5] (mean |x| = 0.6 over half the samples).
  Eigen::Vector4d hand(-0.3, 0.5, 0.3, 0.5);
  EXPECT_LT((mbar - hand).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Scirl, HeuristicTrainingFeatures) {
  const Dataset data = line_data();
  auto phi = std::make_shared<LineFeatures>();
  LstdMuSettings ls;
  ls.gamma = 0.8;
  LstdMuModel m =
      LstdMu(data, phi, nullptr, ls).fit_next_probs(expert_next_action_probs(data, nullptr));
  ScirlSettings s;
  s.lstd = ls;
  const RowMatrixD heur = scirl_training_mu(m, data.observations, data.actions, s);
  const RowMatrixD expert = m.mu(data.observations, data.actions);
  ASSERT_EQ(heur.cols(), 8);
  for (Eigen::Index i = 0; i < heur.rows(); ++i) {
    const int a = data.actions[static_cast<std::size_t>(i)];
    EXPECT_EQ(heur.row(i).segment(4 * a, 4), expert.row(i));
    EXPECT_LT((heur.row(i).segment(4 * (1 - a), 4) - 0.8 * expert.row(i)).cwiseAbs().maxCoeff(),
              1e-15);
  }
  s.non_expert_mu = ScirlNonExpertMu::kLstd;
  EXPECT_EQ(scirl_training_mu(m, data.observations, data.actions, s), m.mu_all(data.observations));
}

TEST(Scirl, HandMadeClassifierProblem) {
  // Two samples, two actions, d = 2: μ(s_0,·) = {(1,0), (0,1)} label 0; μ(s_1,·) = {(0,1), (1,0)}
  // label 1. w = c·(1,−1) with c ≥ 1/2 meets both margins of 1, so J reaches 0 and stops.
  RowMatrixD mu(2, 4);
  mu << 1, 0, 0, 1,  //
      0, 1, 1, 0;
  std::vector<int32_t> labels = {0, 1};
  ScirlSettings s;
  ClassifierResult r = train_structured_classifier(mu, labels, 2, s);
  EXPECT_DOUBLE_EQ(r.objective, 0.0);
  EXPECT_DOUBLE_EQ(r.train_accuracy, 1.0);
  EXPECT_LT(r.iterations_run, s.iterations);  // stopped: the subgradient vanished
  EXPECT_GE(r.w[0] - r.w[1], 1.0 - 1e-12);
  EXPECT_NEAR(r.w[0], -r.w[1], 1e-12);
  // The kept iterate has the lowest J of the path.
  for (double j : r.objectives) EXPECT_GE(j, r.objective);
  EXPECT_DOUBLE_EQ(r.objectives[static_cast<std::size_t>(r.best_iteration)], r.objective);
  // l2 > 0 keeps w finite and J > 0.
  s.l2 = 0.1;
  ClassifierResult reg = train_structured_classifier(mu, labels, 2, s);
  EXPECT_GT(reg.objective, 0.0);
  EXPECT_DOUBLE_EQ(reg.train_accuracy, 1.0);
}

TEST(Scirl, ChainExpertGoingRightIsReproducedAndSubsampled) {
  // Expert: always right, from every state until termination. μ(s, left) is never seen; the
  // decision rule must still pick right everywhere.
  Chain c{6};
  Dataset data;
  data.env_id = "Chain";
  data.num_actions = 2;
  data.observations.resize(0, c.n);
  data.next_observations.resize(0, c.n);
  for (int s0 = 0; s0 < c.n; ++s0) {
    Episode ep;
    const int len = c.n - s0;
    ep.observations = RowMatrixF::Zero(len, c.n);
    ep.next_observations = RowMatrixF::Zero(len, c.n);
    for (int t = 0; t < len; ++t) {
      ep.observations(t, s0 + t) = 1.0f;
      if (t + 1 < len) ep.next_observations(t, s0 + t + 1) = 1.0f;
      ep.actions.push_back(1);
      ep.rewards.push_back(0.0);
    }
    ep.terminated = true;
    data.append_episode(ep);
  }
  auto phi = std::make_shared<TabularFeatures>(c.n, 2);
  for (ScirlNonExpertMu mode : {ScirlNonExpertMu::kHeuristic, ScirlNonExpertMu::kLstd}) {
    ScirlSettings s;
    s.non_expert_mu = mode;
    ScirlResult r = scirl(data, phi, nullptr, nullptr, s);
    EXPECT_DOUBLE_EQ(top_k_match(*r.policy, data, 1).value(), 1.0) << enum_name(mode);
  }
  ScirlSettings s;
  s.max_samples = 7;
  ScirlResult r = scirl(data, phi, nullptr, nullptr, s);
  EXPECT_EQ(r.samples, 7);
  ScirlResult again = scirl(data, phi, nullptr, nullptr, s);
  EXPECT_EQ(r.w, again.w);  // the subsample is seeded
}

TEST(Scirl, BadInputGetsErrors) {
  const Dataset data = line_data();
  auto phi = std::make_shared<LineFeatures>();
  ScirlSettings s;
  s.margin = 0.0;
  EXPECT_THROW(validate(s), Error);
  s = {};
  s.iterations = 0;
  EXPECT_THROW(scirl(data, phi, nullptr, nullptr, s), Error);
  s = {};
  s.step = -1.0;
  EXPECT_THROW(validate(s), Error);
  s = {};
  s.max_samples = 0;
  EXPECT_THROW(validate(s), Error);
  EXPECT_THROW(parse_enum<ScirlNonExpertMu>("guess", "non_expert_mu"), Error);
  EXPECT_EQ(parse_enum<ScirlNonExpertMu>("lstd", "non_expert_mu"), ScirlNonExpertMu::kLstd);
  // Truncated episodes need a fallback policy for the missing next action.
  Dataset cut = data;
  cut.terminated.back() = 0;
  cut.truncated.back() = 1;
  EXPECT_THROW(scirl(cut, phi, nullptr, nullptr), Error);
  EXPECT_THROW(scirl(data, std::make_shared<TabularFeatures>(3, 2), nullptr, nullptr), Error);
  RowMatrixD mu = RowMatrixD::Zero(2, 4);
  std::vector<int32_t> labels = {0, 2};
  EXPECT_THROW(train_structured_classifier(mu, labels, 2, {}), Error);
  labels = {0};
  EXPECT_THROW(train_structured_classifier(mu, labels, 2, {}), Error);
  labels = {0, 1};
  EXPECT_THROW(train_structured_classifier(mu, labels, 1, {}), Error);
  EXPECT_THROW(train_structured_classifier(RowMatrixD::Zero(2, 3), labels, 2, {}), Error);
  mu(0, 0) = std::nan("");
  EXPECT_THROW(train_structured_classifier(mu, labels, 2, {}), Error);
  EXPECT_THROW(LinearScorePolicy(phi, Eigen::VectorXd::Zero(3)), Error);
}

}  // namespace
}  // namespace batchirl::irl
