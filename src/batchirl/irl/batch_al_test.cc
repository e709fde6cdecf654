#include "batchirl/irl/batch_al.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

// A policy identified by an index into a finite set of deterministic policies with known μ: the
// "MDP solver" returns the candidate maximising wᵀμ, as an exact solver on a linear reward would.
class TaggedPolicy : public Policy {
 public:
  explicit TaggedPolicy(int tag) : tag(tag) {}
  int num_actions() const override { return 2; }
  int obs_dim() const override { return 1; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.setConstant(obs.rows(), 2, 0.5f);
  }
  std::string name() const override { return "tagged"; }
  int tag;
};

struct World {
  std::vector<Eigen::VectorXd> candidate_mu;
  std::vector<double> accuracy;
  int solves = 0;

  BatchAlStages stages() {
    BatchAlStages s;
    s.estimate_mu = [this](const Policy& p, int) {
      return candidate_mu[dynamic_cast<const TaggedPolicy&>(p).tag];
    };
    s.solve_mdp = [this](const Eigen::VectorXd& w, int) {
      ++solves;
      int best = 0;
      for (int j = 1; j < static_cast<int>(candidate_mu.size()); ++j) {
        if (w.dot(candidate_mu[j]) > w.dot(candidate_mu[best])) best = j;
      }
      return std::make_shared<TaggedPolicy>(best);
    };
    s.validation_accuracy = [this](const Policy& p) {
      return accuracy[dynamic_cast<const TaggedPolicy&>(p).tag];
    };
    return s;
  }
};

Eigen::VectorXd v2(double a, double b) { return (Eigen::VectorXd(2) << a, b).finished(); }

TEST(BatchAlTest, ConvergesToMarginWhenExpertIsAMixtureOfCandidates) {
  // Candidates at the corners of a square; the expert sits at the middle of the top edge, which
  // only a mixture of candidates 2 and 3 reaches.
  World world{{v2(0, 0), v2(1, 0), v2(0, 1), v2(1, 1)}, {0.5, 0.6, 0.7, 0.8}};
  Eigen::VectorXd mu_e = v2(0.5, 1.0);
  BatchAlSettings settings;
  settings.margin_tolerance = 1e-9;
  BatchAlResult r = run_batch_al(mu_e, std::make_shared<TaggedPolicy>(0), world.stages(), settings);
  EXPECT_EQ(r.stop_reason, "margin");
  EXPECT_LE(r.history.back().margin, 1e-9);
  // The exact mixture reproduces μ_E.
  Eigen::VectorXd mix = Eigen::VectorXd::Zero(2);
  for (std::size_t j = 0; j < r.policies.size(); ++j) mix += r.mixture[j] * r.history[j].mu;
  EXPECT_NEAR((mix - mu_e).norm(), 0.0, 1e-9);
  // Margins never increase as policies are added.
  for (std::size_t j = 1; j < r.history.size(); ++j) {
    EXPECT_LE(r.history[j].margin, r.history[j - 1].margin + 1e-12);
  }
}

TEST(BatchAlTest, StopsAtTheMarginToleranceImmediately) {
  World world{{v2(0, 0), v2(1, 1)}, {0.9, 0.9}};
  BatchAlResult r = run_batch_al(v2(0.05, 0.0), std::make_shared<TaggedPolicy>(0), world.stages());
  EXPECT_EQ(r.stop_reason, "margin");
  EXPECT_EQ(world.solves, 0);
  EXPECT_EQ(r.chosen, 0);  // with no IRL policy, best_irl falls back to π0
}

TEST(BatchAlTest, StopsAfterTwoConsecutiveAccuracyDrops) {
  // The solver cycles through ever-worse policies that never reach the expert.
  World world{{v2(0, 0), v2(-1, 0), v2(0, -1), v2(-1, -1)}, {0.9, 0.8, 0.7, 0.6}};
  BatchAlStages stages = world.stages();
  int next = 0;
  stages.solve_mdp = [&](const Eigen::VectorXd&, int) {
    return std::make_shared<TaggedPolicy>(++next);
  };
  BatchAlResult r = run_batch_al(v2(5, 5), std::make_shared<TaggedPolicy>(0), stages);
  EXPECT_EQ(r.stop_reason, "accuracy");
  ASSERT_EQ(r.policies.size(), 3u);  // π0 (0.9), π1 (0.8: first drop), π2 (0.7: second drop)
  EXPECT_EQ(r.chosen, 1);            // best IRL policy by validation accuracy
}

TEST(BatchAlTest, SmallDropsDoNotStopAndMaxIterationsBounds) {
  World world{{v2(0, 0), v2(-1, 0)}, {0.9, 0.88}};
  BatchAlSettings settings;
  settings.max_iterations = 3;
  BatchAlResult r =
      run_batch_al(v2(5, 5), std::make_shared<TaggedPolicy>(0), world.stages(), settings);
  EXPECT_EQ(r.stop_reason, "max_iterations");
  EXPECT_EQ(world.solves, 3);
  EXPECT_EQ(r.policies.size(), 4u);
}

TEST(BatchAlTest, FinalPolicyChoices) {
  World world{{v2(0, 0), v2(1, 0), v2(0, 1), v2(1, 1)}, {0.95, 0.6, 0.7, 0.8}};
  auto run = [&](FinalPolicy f) {
    BatchAlSettings s;
    s.final_policy = f;
    s.margin_tolerance = 1e-9;
    return run_batch_al(v2(0.5, 1.0), std::make_shared<TaggedPolicy>(0), world.stages(), s);
  };
  BatchAlResult best = run(FinalPolicy::kBest);
  EXPECT_EQ(best.chosen, 0);
  BatchAlResult best_irl = run(FinalPolicy::kBestIrl);
  EXPECT_GE(best_irl.chosen, 1);
  for (std::size_t j = 1; j < best_irl.history.size(); ++j) {
    EXPECT_GE(best_irl.history[best_irl.chosen].validation_top1,
              best_irl.history[j].validation_top1);
  }
  BatchAlResult mix = run(FinalPolicy::kMixture);
  EXPECT_EQ(mix.chosen, -1);
  EXPECT_NE(dynamic_cast<const MixturePolicy*>(mix.final_policy.get()), nullptr);
  EXPECT_EQ(run(FinalPolicy::kLast).chosen,
            static_cast<int>(run(FinalPolicy::kLast).policies.size()) - 1);
}

TEST(BatchAlTest, ProjectionVariantAlsoReducesTheMargin) {
  World world{{v2(0, 0), v2(1, 0), v2(0, 1), v2(1, 1)}, {0.5, 0.6, 0.7, 0.8}};
  BatchAlSettings s;
  s.max_margin = MaxMarginMethod::kProjection;
  s.margin_tolerance = 0.05;
  BatchAlResult r =
      run_batch_al(v2(0.5, 1.0), std::make_shared<TaggedPolicy>(0), world.stages(), s);
  EXPECT_LT(r.history.back().margin, r.history.front().margin);
  EXPECT_NEAR(r.w.norm(), 1.0, 1e-12);
}

TEST(BatchAlTest, RejectsBadInput) {
  World world{{v2(0, 0)}, {0.5}};
  auto pi0 = std::make_shared<TaggedPolicy>(0);
  EXPECT_THROW(run_batch_al(Eigen::VectorXd(), pi0, world.stages()), Error);
  EXPECT_THROW(run_batch_al(v2(NAN, 0), pi0, world.stages()), Error);
  EXPECT_THROW(run_batch_al(v2(1, 0), nullptr, world.stages()), Error);
  EXPECT_THROW(run_batch_al(v2(1, 0), pi0, BatchAlStages{}), Error);
  BatchAlSettings s;
  s.max_iterations = 0;
  EXPECT_THROW(run_batch_al(v2(1, 0), pi0, world.stages(), s), Error);
  // μ of the wrong width from the estimator.
  BatchAlStages bad = world.stages();
  bad.estimate_mu = [](const Policy&, int) { return Eigen::VectorXd::Zero(3).eval(); };
  EXPECT_THROW(run_batch_al(v2(1, 0), pi0, bad), Error);
  EXPECT_THROW(parse_enum<FinalPolicy>("nope", "final_policy"), Error);
  EXPECT_THROW(parse_enum<MaxMarginMethod>("nope", "max_margin"), Error);
}

}  // namespace
}  // namespace batchirl
