#include "batchirl/il/continuous_bc.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/il/test_util.h"
#include "batchirl/methods/method.h"
#include "batchirl/rl/action_match.h"

namespace batchirl::il {
namespace {

using fixtures::smooth_box;
namespace fs = std::filesystem;

constexpr double kNoise = 0.05;

TrilSettings small_bc_settings() {
  TrilSettings s;
  s.hidden = {32, 32};
  s.feature_dim = 16;
  s.adam.lr = 1e-3;
  s.max_iterations = 3000;
  s.eval_every = 250;
  s.patience = 100;
  s.batch_size = 32;
  return s;
}

Split box_split(int episodes = 10, uint64_t seed = 1) {
  return split_episodes(smooth_box(episodes, 200, 4, kNoise, seed), {0.7, 0, 0.0});
}

std::string error_of_bc(const Split& split, const TrilSettings& s) {
  try {
    train_continuous_bc(split, s);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ContinuousBc, LearnsANonlinearMapBelowAnyLinearOne) {
  const Split split = box_split();
  const ContinuousBcModel m = train_continuous_bc(split, small_bc_settings());
  // The best linear map leaves MSE ≈ 0.043 (sin's and the product's nonlinear parts, plus the
  // noise 0.0025); the MLP must get well under it on episodes it never trained on.
  const Dataset fresh = smooth_box(5, 200, 4, kNoise, 99);
  const double mse = greedy_action_mse(*m.policy(), fresh);
  EXPECT_LT(mse, 0.015);
  EXPECT_GT(mse, 0.5 * kNoise * kNoise);  // no regression beats the noise
  EXPECT_LT(m.history.best_val_mse, 0.015);
  EXPECT_EQ(m.history.train_transitions, 1400);
  EXPECT_EQ(m.history.validation_transitions, 600);
  // Before training the head is near zero, so the MSE is the actions' second moment (≈ 0.33).
  EXPECT_GT(m.history.val_mse.front(), 0.2);
}

TEST(ContinuousBc, KeepsTheBestValidationWeights) {
  const Split split = box_split();
  const ContinuousBcModel m = train_continuous_bc(split, small_bc_settings());
  const auto& h = m.history;
  ASSERT_FALSE(h.val_mse.empty());
  const auto best = std::min_element(h.val_mse.begin(), h.val_mse.end());
  EXPECT_EQ(h.best_val_mse, *best);
  EXPECT_EQ(h.best_iteration, h.iterations[best - h.val_mse.begin()]);
  // The policy holds those weights: its validation MSE is the recorded best (float forward).
  EXPECT_NEAR(greedy_action_mse(*m.policy(), split.validation), h.best_val_mse,
              1e-5 * h.best_val_mse);
  EXPECT_EQ(h.iterations_run, 3000);
  EXPECT_FALSE(h.stopped_early);
}

TEST(ContinuousBc, EarlyStopsOnAStalledValidationLoss) {
  TrilSettings s = small_bc_settings();
  s.max_iterations = 50000;
  s.patience = 3;
  s.min_improvement = 1e-2;  // no evaluation after the first few can improve this much
  const ContinuousBcModel m = train_continuous_bc(box_split(), s);
  EXPECT_TRUE(m.history.stopped_early);
  EXPECT_LT(m.history.iterations_run, 50000);
}

TEST(ContinuousBc, FixedStoppingRunsEveryStepAndKeepsTheLastWeights) {
  TrilSettings s = small_bc_settings();
  s.max_iterations = 2000;
  s.patience = 1;
  s.min_improvement = 1.0;  // would stop at the second evaluation under kValidation
  s.stopping = TrilStopping::kFixed;
  const Split split = box_split(4);
  const ContinuousBcModel m = train_continuous_bc(split, s);
  EXPECT_EQ(m.history.iterations_run, 2000);
  EXPECT_FALSE(m.history.stopped_early);
  EXPECT_EQ(m.history.best_iteration, 2000);
  EXPECT_EQ(m.history.best_val_mse, m.history.val_mse.back());
  s.stopping = TrilStopping::kValidation;
  EXPECT_TRUE(train_continuous_bc(split, s).history.stopped_early);
}

// allow_untrained = false (il/tril.h): with validation targets negated no trained evaluation
// beats the near-zero untrained head, which the default keeps and this never does.
TEST(ContinuousBc, WithoutAllowUntrainedTheInitialisationIsNeverKept) {
  Split split = box_split(6);
  split.validation.continuous_actions *= -1.0f;
  TrilSettings s = small_bc_settings();
  s.max_iterations = 1000;
  const ContinuousBcModel kept = train_continuous_bc(split, s);
  EXPECT_EQ(kept.history.best_iteration, 0);
  s.allow_untrained = false;
  const ContinuousBcModel trained = train_continuous_bc(split, s);
  const auto& v = trained.history.val_mse;
  EXPECT_GT(trained.history.best_iteration, 0);
  EXPECT_EQ(trained.history.best_val_mse, *std::min_element(v.begin() + 1, v.end()));
  EXPECT_LT(v.front(), trained.history.best_val_mse);
}

TEST(ContinuousBc, FitsSigmaToTheResidualNoise) {
  const ContinuousBcModel m = train_continuous_bc(box_split(20), small_bc_settings());
  for (double log_std : m.policy()->log_std()) {
    const double sigma = std::exp(log_std);
    // The residual is the noise plus what the fit leaves: above 0.05, and not by much.
    EXPECT_GT(sigma, 0.8 * kNoise);
    EXPECT_LT(sigma, 2.5 * kNoise);
  }
}

TEST(ContinuousBc, SameSeedSameModelOtherSeedOther) {
  TrilSettings s = small_bc_settings();
  s.max_iterations = 500;
  const Split split = box_split(4);
  const ContinuousBcModel a = train_continuous_bc(split, s), b = train_continuous_bc(split, s);
  EXPECT_EQ(a.network.params(), b.network.params());
  s.seed = 1;
  const ContinuousBcModel c = train_continuous_bc(split, s);
  EXPECT_NE(a.network.params(), c.network.params());
}

TEST(ContinuousBc, SavedFileLoadsAsTheSameGaussianPolicy) {
  TrilSettings s = small_bc_settings();
  s.max_iterations = 500;
  const Split split = box_split(4);
  const ContinuousBcModel m = train_continuous_bc(split, s);
  const fs::path path = fs::temp_directory_path() / "batchirl_continuous_bc_test.h5";
  save_continuous_bc(path, m);
  const auto loaded = load_policy_file(path);
  EXPECT_EQ(loaded->name(), "gaussian");
  ActionBatch x, y;
  m.policy()->act(split.validation.observations, nullptr, x);
  loaded->act(split.validation.observations, nullptr, y);
  EXPECT_EQ(x.values, y.values);
  std::vector<double> lx, ly;
  m.policy()->log_prob(split.validation.observations, x, lx);
  loaded->log_prob(split.validation.observations, x, ly);
  EXPECT_EQ(lx, ly);
  // Read back whole: settings, dimensions and history as trained.
  const ContinuousBcModel back = load_continuous_bc(path);
  EXPECT_EQ(back.network.params(), m.network.params());
  EXPECT_EQ(back.history.val_mse, m.history.val_mse);
  EXPECT_EQ(back.history.best_iteration, m.history.best_iteration);
  EXPECT_EQ(back.settings.hidden, m.settings.hidden);
  EXPECT_EQ(back.act_dim, 2);
  fs::remove(path);
}

TEST(ContinuousBc, RejectsDiscreteMismatchedOrNonFiniteData) {
  const TrilSettings s = small_bc_settings();
  Split discrete = split_episodes(fixtures::synthetic(4, 20, 3, 2, 0), {});
  EXPECT_NE(error_of_bc(discrete, s).find("discrete actions"), std::string::npos);

  Split mismatched = box_split(4);
  mismatched.validation = split_episodes(smooth_box(4, 20, 5, kNoise, 3), {}).train;
  EXPECT_NE(error_of_bc(mismatched, s).find("does not match the train split"), std::string::npos);

  Split nan = box_split(4);
  nan.train.continuous_actions(3, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(error_of_bc(nan, s).find("actions row 3 column 1"), std::string::npos)
      << error_of_bc(nan, s);

  TrilSettings bad = s;
  bad.batch_size = 0;
  EXPECT_NE(error_of_bc(box_split(4), bad).find("batch_size"), std::string::npos);
}

TEST(GreedyActionMse, IsTheMeanSquaredErrorOfTheGreedyAction) {
  TrilSettings s = small_bc_settings();
  s.max_iterations = 200;
  const Split split = box_split(4);
  const auto policy = train_continuous_bc(split, s).policy();
  ActionBatch greedy;
  policy->act(split.validation.observations, nullptr, greedy);
  const RowMatrixF& a = split.validation.continuous_actions;
  const double expected = (greedy.values.cast<double>() - a.cast<double>()).squaredNorm() /
                          static_cast<double>(a.size());
  EXPECT_NEAR(greedy_action_mse(*policy, split.validation), expected, 1e-12 * expected);
  // Discrete data, or a policy of another width, is an Error, not a number.
  EXPECT_THROW(greedy_action_mse(*policy, fixtures::synthetic(2, 5, 4, 2, 0)), Error);
  EXPECT_THROW(greedy_action_mse(*policy, smooth_box(1, 5, 3, kNoise, 0)), Error);
}

}  // namespace
}  // namespace batchirl::il
