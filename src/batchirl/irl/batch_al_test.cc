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

BatchAlProblem problem(const Eigen::VectorXd& mu_expert) { return {mu_expert, {}, {}}; }

// The thesis's stopping rules (margin 0.1, two accuracy drops, ≤ max_iterations).
BatchAlSettings thesis() {
  BatchAlSettings s;
  s.stop_rule = StopRule::kThesis;
  return s;
}

TEST(BatchAlTest, ConvergesToMarginWhenExpertIsAMixtureOfCandidates) {
  // Candidates at the corners of a square; the expert sits at the middle of the top edge, which
  // only a mixture of candidates 2 and 3 reaches.
  World world{{v2(0, 0), v2(1, 0), v2(0, 1), v2(1, 1)}, {0.5, 0.6, 0.7, 0.8}};
  Eigen::VectorXd mu_e = v2(0.5, 1.0);
  BatchAlSettings settings = thesis();
  settings.margin_tolerance = 1e-9;
  BatchAlResult r =
      run_batch_al(problem(mu_e), std::make_shared<TaggedPolicy>(0), world.stages(), settings);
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
  BatchAlResult r = run_batch_al(problem(v2(0.05, 0.0)), std::make_shared<TaggedPolicy>(0),
                                 world.stages(), thesis());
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
  BatchAlResult r =
      run_batch_al(problem(v2(5, 5)), std::make_shared<TaggedPolicy>(0), stages, thesis());
  EXPECT_EQ(r.stop_reason, "accuracy");
  ASSERT_EQ(r.policies.size(), 3u);  // π0 (0.9), π1 (0.8: first drop), π2 (0.7: second drop)
  EXPECT_EQ(r.chosen, 1);            // best IRL policy by validation accuracy
}

TEST(BatchAlTest, SmallDropsDoNotStopAndMaxIterationsBounds) {
  World world{{v2(0, 0), v2(-1, 0)}, {0.9, 0.88}};
  BatchAlSettings settings = thesis();
  settings.max_iterations = 3;
  BatchAlResult r =
      run_batch_al(problem(v2(5, 5)), std::make_shared<TaggedPolicy>(0), world.stages(), settings);
  EXPECT_EQ(r.stop_reason, "max_iterations");
  EXPECT_EQ(world.solves, 3);
  EXPECT_EQ(r.policies.size(), 4u);
}

TEST(BatchAlTest, FinalPolicyChoices) {
  World world{{v2(0, 0), v2(1, 0), v2(0, 1), v2(1, 1)}, {0.95, 0.6, 0.7, 0.8}};
  auto run = [&](FinalPolicy f) {
    BatchAlSettings s = thesis();
    s.final_policy = f;
    s.margin_tolerance = 1e-9;
    return run_batch_al(problem(v2(0.5, 1.0)), std::make_shared<TaggedPolicy>(0), world.stages(),
                        s);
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
  BatchAlSettings s = thesis();
  s.max_margin = MaxMarginMethod::kProjection;
  s.margin_tolerance = 0.05;
  BatchAlResult r =
      run_batch_al(problem(v2(0.5, 1.0)), std::make_shared<TaggedPolicy>(0), world.stages(), s);
  EXPECT_LT(r.history.back().margin, r.history.front().margin);
  EXPECT_NEAR(r.w.norm(), 1.0, 1e-12);
}

TEST(BatchAlTest, RejectsBadInput) {
  World world{{v2(0, 0)}, {0.5}};
  auto pi0 = std::make_shared<TaggedPolicy>(0);
  EXPECT_THROW(run_batch_al(problem(Eigen::VectorXd()), pi0, world.stages()), Error);
  EXPECT_THROW(run_batch_al(problem(v2(NAN, 0)), pi0, world.stages()), Error);
  EXPECT_THROW(run_batch_al(problem(v2(1, 0)), nullptr, world.stages()), Error);
  EXPECT_THROW(run_batch_al(problem(v2(1, 0)), pi0, BatchAlStages{}), Error);
  BatchAlSettings s;
  s.max_iterations = 0;
  EXPECT_THROW(run_batch_al(problem(v2(1, 0)), pi0, world.stages(), s), Error);
  // μ of the wrong width from the estimator.
  BatchAlStages bad = world.stages();
  bad.estimate_mu = [](const Policy&, int) { return Eigen::VectorXd::Zero(3).eval(); };
  EXPECT_THROW(run_batch_al(problem(v2(1, 0)), pi0, bad), Error);
  EXPECT_THROW(parse_enum<FinalPolicy>("nope", "final_policy"), Error);
  EXPECT_THROW(parse_enum<MaxMarginMethod>("nope", "max_margin"), Error);
}

// Why the thesis's loop stops at a warm start that already matches the expert: the first
// hyperplane is fitted to the gap between μ_E and μ^{π0}, which here is estimator noise.
// The noise rule takes π0 out of the max-margin set and fits w against the uniform contrast.
TEST(BatchAlTest, NoiseRuleFitsTheRewardAgainstTheContrastWhenPi0MatchesTheExpert) {
  // Candidate 0 (π0) sits at μ_E + noise; candidate 1 is what the solver finds for a reward
  // pointing from the contrast to the expert; the contrast (uniform) is far away.
  const Eigen::VectorXd mu_e = v2(1.0, 1.0);
  World world{{v2(1.0, 1.002), v2(0.999, 1.0)}, {1.0, 1.0}};
  BatchAlProblem p{mu_e, {}, {{"uniform", v2(0.0, 0.2)}}};

  // The thesis's loop (no contrast) stops at π0 with the noise direction as its reward.
  BatchAlResult old =
      run_batch_al(problem(mu_e), std::make_shared<TaggedPolicy>(0), world.stages(), thesis());
  EXPECT_EQ(old.stop_reason, "margin");
  EXPECT_EQ(world.solves, 0);
  // With π0 in the set the thesis's w is the noise direction μ_E − μ^{π0}: (0, −1).
  EXPECT_NEAR(old.w[1], -1.0, 1e-9);

  BatchAlSettings s;  // defaults: noise rule
  ASSERT_EQ(s.stop_rule, StopRule::kNoise);
  BatchAlResult r = run_batch_al(p, std::make_shared<TaggedPolicy>(0), world.stages(), s);
  EXPECT_TRUE(r.history[0].matched);
  EXPECT_EQ(world.solves, 1);  // min_iterations = 1: the loop makes its solve
  EXPECT_EQ(r.stop_reason, "matched");
  ASSERT_EQ(r.policies.size(), 2u);
  EXPECT_TRUE(r.history[1].matched);
  // τ = 0.1 · ‖μ_E − μ_uniform‖ (no episode rows: no bootstrap part).
  EXPECT_DOUBLE_EQ(r.tolerance, 0.1 * (mu_e - v2(0.0, 0.2)).norm());
  EXPECT_EQ(r.tolerance_bootstrap, 0.0);
  // w separates the expert from chance: the unit vector from the contrast to μ_E.
  const Eigen::VectorXd expected = (mu_e - v2(0.0, 0.2)).normalized();
  EXPECT_NEAR((r.w - expected).norm(), 0.0, 1e-9);
  EXPECT_EQ(r.chosen, 1);
  EXPECT_EQ(r.mixture_members, std::vector<std::string>{"uniform"});
}

TEST(BatchAlTest, NoiseRuleKeepsUnmatchedPoliciesAndRunsToMaxIterations) {
  // The solver's policies stay far from μ_E: each joins the set, the margin shrinks, no match.
  World world{{v2(0, 0), v2(1, 0), v2(0, 1), v2(1, 1)}, {0.5, 0.6, 0.7, 0.8}};
  BatchAlSettings s;
  s.max_iterations = 3;
  s.match_fraction = 0.0;  // τ = 0: nothing matches
  BatchAlProblem p{v2(0.5, 2.0), {}, {{"uniform", v2(-1, -1)}}};
  BatchAlResult r = run_batch_al(p, std::make_shared<TaggedPolicy>(0), world.stages(), s);
  EXPECT_EQ(r.stop_reason, "max_iterations");
  EXPECT_EQ(world.solves, 3);
  for (const auto& row : r.history) EXPECT_FALSE(row.matched);
  EXPECT_EQ(r.mixture_members.front(), "uniform");
  EXPECT_EQ(r.mixture_members.size(), 1u + r.policies.size());
  EXPECT_EQ(r.mixture_policy.front(), -1);
}

TEST(BatchAlTest, NoiseRuleWithoutContrastStopsWhenEverythingMatches) {
  World world{{v2(1, 1)}, {0.9}};
  BatchAlSettings s;
  BatchAlProblem p{v2(1, 1), {}, {}};
  // τ = 0 but the gap is exactly 0: π0 matches and the set is empty, so no w exists.
  BatchAlResult r = run_batch_al(p, std::make_shared<TaggedPolicy>(0), world.stages(), s);
  EXPECT_EQ(r.stop_reason, "matched");
  EXPECT_EQ(world.solves, 0);
  EXPECT_EQ(r.w.norm(), 0.0);
  EXPECT_EQ(r.chosen, 0);
}

TEST(BatchAlTest, MixtureNeverReturnsTheContrast) {
  World world{{v2(0, 0), v2(1, 0), v2(0, 1), v2(1, 1)}, {0.5, 0.6, 0.7, 0.8}};
  BatchAlSettings s;
  s.final_policy = FinalPolicy::kMixture;
  s.match_fraction = 0.0;
  s.max_iterations = 2;
  BatchAlProblem p{v2(0.5, 2.0), {}, {{"uniform", v2(-1, -1)}}};
  BatchAlResult r = run_batch_al(p, std::make_shared<TaggedPolicy>(0), world.stages(), s);
  ASSERT_EQ(r.chosen, -1);
  const auto* mix = dynamic_cast<const MixturePolicy*>(r.final_policy.get());
  ASSERT_NE(mix, nullptr);
}

TEST(BatchAlTest, BootstrapToleranceIsTheQuantileOfResampledExpertMeans) {
  // Two episodes a, b: a bootstrap mean is a, b (prob. 1/4 each) or (a+b)/2 (1/2), at distance
  // ‖a−b‖/2, ‖a−b‖/2 or 0 from μ_E; the 95% quantile is ‖a−b‖/2.
  RowMatrixD rows(2, 2);
  rows << 0.0, 0.0, 0.6, 0.8;
  BatchAlProblem p{rows.colwise().mean().transpose(), rows, {{"uniform", v2(3.3, 4.4)}}};
  BatchAlSettings s;
  s.bootstrap_samples = 400;
  auto [boot, contrast] = noise_tolerance(p, s);
  EXPECT_DOUBLE_EQ(boot, 0.5);
  EXPECT_NEAR(contrast, 0.1 * 5.0, 1e-12);  // ‖(0.3,0.4) − (3.3,4.4)‖ = 5
  // One episode: no spread to resample.
  BatchAlProblem one{v2(0.6, 0.8), rows.bottomRows(1), {}};
  EXPECT_EQ(noise_tolerance(one, s).first, 0.0);
  // The same seed gives the same τ; the draw depends on the seed.
  RowMatrixD many(5, 1);
  many << 0, 1, 2, 3, 10;
  BatchAlProblem p5{many.colwise().mean().transpose(), many, {}};
  s.bootstrap_quantile = 0.5;
  EXPECT_EQ(noise_tolerance(p5, s).first, noise_tolerance(p5, s).first);
  BatchAlSettings other = s;
  other.seed = 99;
  other.bootstrap_samples = 7;
  s.bootstrap_samples = 7;
  EXPECT_NE(noise_tolerance(p5, s).first, noise_tolerance(p5, other).first);
}

TEST(BatchAlTest, SettingsAreValidated) {
  BatchAlSettings s;
  s.min_iterations = 11;
  EXPECT_THROW(validate(s), Error);
  s = {};
  s.match_fraction = 1.5;
  EXPECT_THROW(validate(s), Error);
  s = {};
  s.bootstrap_quantile = 0;
  EXPECT_THROW(validate(s), Error);
  EXPECT_THROW(parse_enum<StopRule>("sometimes", "stop_rule"), Error);
  EXPECT_EQ(parse_enum<Contrast>("uniform", "contrast"), Contrast::kUniform);
}

}  // namespace
}  // namespace batchirl
