// TRIL's tests in one file (gradients, training, early stopping, features, model files, errors):
// about 540 lines, kept together because they share the fixtures at the top.
#include "batchirl/il/tril.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/data/test_util.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/il/test_util.h"
#include "batchirl/nn/gradcheck.h"
#include "batchirl/nn/losses.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/rl/rollout.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl::il {
namespace {

using MatD = nn::RowMatrix<double>;
using fixtures::synthetic;

TrilSettings small_tril_settings() {
  TrilSettings s;
  s.hidden = {32, 32};
  s.feature_dim = 16;
  s.adam.lr = 1e-3;
  s.max_iterations = 1500;
  s.eval_every = 250;
  s.patience = 100;
  s.batch_size = 32;
  return s;
}

// --- the objective's gradient ---------------------------------------------------------------

void check_objective_gradient(double lambda, TransitionLoss loss) {
  TrilSettings s;
  s.hidden = {5, 4};
  s.feature_dim = 3;
  s.lambda = lambda;
  s.head_gain = 0.7;  // large enough that both heads' terms matter
  const int obs_dim = 3, num_actions = 3, batch = 6;
  nn::Network<double> net(tril_architecture(s, obs_dim, num_actions), 11);
  Pcg64 rng(5);
  for (Eigen::Index i = 0; i < net.num_params(); ++i) net.params()[i] += 0.1 * rng.normal();
  MatD x(batch, obs_dim), next(batch, obs_dim);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.normal();
  for (Eigen::Index i = 0; i < next.size(); ++i) next.data()[i] = rng.normal();
  const std::vector<int> actions = {0, 2, 1, 1, 0, 2};
  TrilObjective<double> objective(lambda, loss);
  auto f = [&] { return objective.evaluate(net, x, actions, next, false).total; };
  net.zero_grad();
  const auto terms = objective.evaluate(net, x, actions, next, true);
  EXPECT_NEAR(terms.total, terms.ce + lambda * terms.transition, 1e-12);
  if (lambda > 0) {
    EXPECT_GT(terms.transition, 0.0);
  }
  const nn::Vector<double> grads = net.grads();
  nn::testing::expect_gradient(f, net.params().data(), grads.data(), net.num_params(),
                               std::string("tril dθ ") + enum_name(loss));
  if (lambda > 0) {
    // Every part receives gradient: trunk from both heads, and the transition head itself.
    const int trans = net.part("transition");
    EXPECT_GT(net.weight_grad(trans, 0).norm(), 0.0);
    EXPECT_GT(net.weight_grad(net.part("trunk"), 0).norm(), 0.0);
    const double log_std_grad = net.vector_grad("log_std").norm();
    if (loss == TransitionLoss::kMse) {
      EXPECT_EQ(log_std_grad, 0.0);
    } else {
      EXPECT_GT(log_std_grad, 0.0);
    }
  }
}

TEST(TrilTest, ObjectiveGradientMatchesFiniteDifferencesMse) {
  check_objective_gradient(1.4, TransitionLoss::kMse);
}
TEST(TrilTest, ObjectiveGradientMatchesFiniteDifferencesGaussianNll) {
  check_objective_gradient(0.8, TransitionLoss::kGaussianNll);
}
TEST(TrilTest, ObjectiveGradientMatchesFiniteDifferencesBc) {
  check_objective_gradient(0.0, TransitionLoss::kMse);
}

// --- learning -------------------------------------------------------------------------------

TEST(TrilTest, LearnsASignTaskToHighValidationAccuracy) {
  const Dataset data = synthetic(20, 50, 3, 2, 1);
  const TrilModel model = train_tril(data, small_tril_settings());
  const auto& h = model.history;
  ASSERT_FALSE(h.val_accuracy.empty());
  EXPECT_EQ(h.iterations.front(), 0);
  // Validation accuracy of the weights kept (the best validation loss).
  const Split split = split_episodes(data, {0.7, model.settings.seed});
  const TrilPolicy policy(model);
  const double val_acc = top_k_match(policy, split.validation, 1).value();
  EXPECT_GT(val_acc, 0.95);
  EXPECT_EQ(policy.name(), "tril");
  // On fresh data from the same task as well.
  EXPECT_GT(top_k_match(policy, synthetic(5, 50, 3, 2, 99), 1).value(), 0.95);
  // The recorded accuracy at the best iteration is the same number.
  for (std::size_t i = 0; i < h.iterations.size(); ++i)
    if (h.iterations[i] == h.best_iteration) {
      EXPECT_DOUBLE_EQ(h.val_accuracy[i], val_acc);
    }
  EXPECT_LT(h.best_val_loss, h.val_loss.front());
}

TEST(TrilTest, LambdaZeroHasNoTransitionHeadAndIsBehaviourCloning) {
  const Dataset data = synthetic(6, 30, 3, 3, 2);
  TrilSettings s = small_tril_settings();
  s.max_iterations = 200;
  s.eval_every = 100;
  const TrilModel bc = train_bc(data, s);
  EXPECT_FALSE(bc.has_transition_head());
  EXPECT_TRUE(bc.network.architecture().vectors.empty());
  EXPECT_EQ(bc.network.num_parts(), 2);
  EXPECT_EQ(TrilPolicy(bc).name(), "bc");
  EXPECT_THROW(bc.predict_next_state(data.observations, data.actions), Error);
  for (double v : bc.history.val_transition) EXPECT_EQ(v, 0.0);
  s.lambda = 0.0;
  const TrilModel same = train_tril(data, s);
  EXPECT_EQ(same.network.params(), bc.network.params());

  // With λ = 0 the TRIL objective on the TRIL network gives exactly BC's gradient for the trunk
  // and action head (same initial draws: those parts come first), and none for the rest.
  TrilSettings with = s;
  with.lambda = 1.4;
  nn::Network<double> tril_net(tril_architecture(with, 3, 3), 7);
  nn::Network<double> bc_net(tril_architecture(s, 3, 3), 7);
  const Eigen::Index shared = bc_net.num_params();
  ASSERT_GT(tril_net.num_params(), shared);
  EXPECT_EQ(tril_net.params().head(shared), bc_net.params());
  MatD x = data.observations.topRows(20).cast<double>();
  MatD next = data.next_observations.topRows(20).cast<double>();
  std::vector<int> actions(data.actions.begin(), data.actions.begin() + 20);
  TrilObjective<double> zero(0.0, TransitionLoss::kMse);
  tril_net.zero_grad();
  bc_net.zero_grad();
  const auto t1 = zero.evaluate(tril_net, x, actions, next, true);
  const auto t2 = zero.evaluate(bc_net, x, actions, next, true);
  EXPECT_EQ(t1.total, t2.total);
  EXPECT_EQ(t1.transition, 0.0);
  EXPECT_EQ(tril_net.grads().head(shared), bc_net.grads());
  EXPECT_EQ(tril_net.grads().tail(tril_net.num_params() - shared).norm(), 0.0);
}

// Behaviour cloning reads no s': on (s, a)-only data it trains to the very same weights; TRIL's
// transition head needs s' and says so.
TEST(TrilTest, BcRunsOnSaOnlyDataAndTrilNeedsNextObservations) {
  const Dataset data = synthetic(6, 30, 3, 3, 2);
  const Dataset sa = without_next_observations(data);
  TrilSettings s = small_tril_settings();
  s.max_iterations = 200;
  s.eval_every = 100;
  EXPECT_EQ(train_bc(sa, s).network.params(), train_bc(data, s).network.params());
  s.lambda = 1.0;
  try {
    train_tril(sa, s);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "tril (lambda > 0: the transition head) needs next observations (s'); the "
                 "dataset has none (an (s, a)-only dataset)");
  }
}

TEST(TrilTest, TransitionLossFallsOnLinearDynamics) {
  const Dataset data = synthetic(10, 50, 3, 2, 3);
  for (auto loss : {TransitionLoss::kMse, TransitionLoss::kGaussianNll}) {
    TrilSettings s = small_tril_settings();
    s.transition_loss = loss;
    const TrilModel model = train_tril(data, s);
    const auto& h = model.history;
    SCOPED_TRACE(enum_name(loss));
    ASSERT_TRUE(model.has_transition_head());
    if (loss == TransitionLoss::kMse) {
      EXPECT_LT(h.val_transition.back(), 0.1 * h.val_transition.front());
      // Raw-unit predictions on fresh data are close to the true linear dynamics.
      const Dataset fresh = synthetic(2, 50, 3, 2, 77);
      const RowMatrixF pred = model.predict_next_state(fresh.observations, fresh.actions);
      const double rmse = std::sqrt((pred - fresh.next_observations).squaredNorm() /
                                    static_cast<double>(pred.size()));
      const double scale =
          std::sqrt(fresh.next_observations.squaredNorm() / static_cast<double>(pred.size()));
      EXPECT_LT(rmse, 0.25 * scale);
      EXPECT_EQ(model.network.vector("log_std").norm(), 0.0);  // untouched by the MSE
    } else {
      EXPECT_LT(h.val_transition.back(), h.val_transition.front() - 1.0);
      EXPECT_LT(model.network.vector("log_std").maxCoeff(), 0.0);  // σ learned below 1
    }
  }
}

// --- features -------------------------------------------------------------------------------

TEST(TrilFeaturesTest, BoundsAndDimensionsOfEachMode) {
  const Dataset data = synthetic(6, 30, 3, 3, 4);
  TrilSettings s = small_tril_settings();
  s.max_iterations = 300;
  s.eval_every = 100;
  const TrilModel model = train_tril(data, s);
  const int f = 16, na = 3;
  // Ordinary states plus far-away ones (clipped by the normaliser, saturating tanh).
  RowMatrixF obs = data.observations.topRows(40);
  obs.row(0).setConstant(1e6f);
  obs.row(1).setConstant(-1e6f);
  std::vector<int32_t> actions(40);
  for (int i = 0; i < 40; ++i) actions[i] = i % na;
  const RowMatrixF h = model.trunk_features(obs);
  ASSERT_EQ(h.cols(), f);

  RowMatrixD out;
  TrilFeatures onehot(model);  // default mode
  EXPECT_EQ(onehot.mode(), TrilFeatureMode::kTrunkOnehot);
  EXPECT_EQ(onehot.name(), "tril:trunk_onehot");
  EXPECT_EQ(onehot.dim(), f + na);
  onehot.features(obs, actions, out);
  ASSERT_EQ(out.rows(), 40);
  ASSERT_EQ(out.cols(), f + na);
  EXPECT_GE(out.minCoeff(), 0.0);
  EXPECT_LE(out.maxCoeff(), 1.0);
  for (int i = 0; i < 40; ++i) {
    for (int k = 0; k < f; ++k) EXPECT_DOUBLE_EQ(out(i, k), (double(h(i, k)) + 1.0) / 2.0);
    for (int a = 0; a < na; ++a) EXPECT_EQ(out(i, f + a), a == actions[i] ? 1.0 : 0.0);
  }

  TrilFeatures by_action(model, parse_enum<TrilFeatureMode>("trunk_by_action", "mode"));
  EXPECT_EQ(by_action.dim(), f * na);
  by_action.features(obs, actions, out);
  ASSERT_EQ(out.cols(), f * na);
  EXPECT_GE(out.minCoeff(), 0.0);
  EXPECT_LE(out.maxCoeff(), 1.0);
  for (int i = 0; i < 40; ++i)
    for (int a = 0; a < na; ++a)
      for (int k = 0; k < f; ++k)
        EXPECT_DOUBLE_EQ(out(i, a * f + k), a == actions[i] ? (double(h(i, k)) + 1.0) / 2.0 : 0.0);

  TrilFeatures authors(model, TrilFeatureMode::kAuthors);
  EXPECT_EQ(authors.dim(), f + na);
  authors.features(obs, actions, out);
  EXPECT_GE(out.minCoeff(), -1.0);
  EXPECT_LE(out.maxCoeff(), 1.0);
  EXPECT_LT(out.leftCols(f).minCoeff(), 0.0);  // genuinely the raw tanh range
  EXPECT_EQ(out.leftCols(f), h.cast<double>());

  actions[3] = na;
  EXPECT_THROW(onehot.features(obs, actions, out), Error);
  EXPECT_THROW(onehot.features(obs.leftCols(2), std::vector<int32_t>(40, 0), out), Error);
  EXPECT_THROW(onehot.features(obs, std::vector<int32_t>(39, 0), out), Error);
  EXPECT_THROW(parse_enum<TrilFeatureMode>("sigmoid", "mode"), Error);
}

// --- early stopping -------------------------------------------------------------------------

TEST(TrilEarlyStoppingTest, ScriptedLossSequence) {
  EarlyStopping es(0.01, 3);
  struct Step {
    double loss;
    bool best, stop;
    int bad;
  };
  // 0.5 → 0.495 is the best so far but no improvement by more than δ (reference stays 0.5);
  // 0.489 improves on the reference by 0.011 and resets the count.
  const std::vector<Step> script = {{1.0, true, false, 0},   {0.5, true, false, 0},
                                    {0.495, true, false, 1}, {0.6, false, false, 2},
                                    {0.489, true, false, 0}, {0.485, true, false, 1},
                                    {0.484, true, false, 2}, {0.49, false, true, 3}};
  for (std::size_t i = 0; i < script.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(es.update(script[i].loss), script[i].stop);
    EXPECT_EQ(es.last_was_best(), script[i].best);
    EXPECT_EQ(es.evaluations_without_improvement(), script[i].bad);
  }
  EXPECT_DOUBLE_EQ(es.best(), 0.484);

  EarlyStopping nan(0.0, 2);
  EXPECT_FALSE(nan.update(std::nan("")));
  EXPECT_FALSE(nan.last_was_best());
  EXPECT_TRUE(nan.update(std::nan("")));

  EarlyStopping below(0.0, 100, 0.1);
  EXPECT_FALSE(below.update(0.5));
  EXPECT_TRUE(below.update(0.09));
  EXPECT_THROW(EarlyStopping(-1.0, 3), Error);
  EXPECT_THROW(EarlyStopping(0.0, 0), Error);
}

TEST(TrilEarlyStoppingTest, TrainingStopsAndKeepsTheBestWeights) {
  const Dataset data = synthetic(6, 30, 3, 2, 5);
  TrilSettings s = small_tril_settings();
  s.eval_every = 50;
  s.max_iterations = 5000;
  s.min_improvement = 1e9;  // nothing after the first evaluation counts as an improvement
  s.patience = 2;
  const TrilModel model = train_tril(data, s);
  const auto& h = model.history;
  EXPECT_TRUE(h.stopped_early);
  EXPECT_EQ(h.iterations_run, 100);
  EXPECT_EQ(h.iterations, (std::vector<int64_t>{0, 50, 100}));
  // The kept weights reproduce the best validation loss recorded.
  const Split split = split_episodes(data, {0.7, s.seed});
  RowMatrixF x = model.normalise(split.validation.observations);
  RowMatrixF next = model.normalise(split.validation.next_observations);
  nn::Network<float> net = model.network;
  TrilObjective<float> objective(s.lambda, s.transition_loss);
  const double loss = objective.evaluate(net, x, split.validation.actions, next, false).total;
  EXPECT_DOUBLE_EQ(loss, h.best_val_loss);
  double min_loss = h.val_loss[0];
  for (double v : h.val_loss) min_loss = std::min(min_loss, v);
  EXPECT_EQ(h.best_val_loss, min_loss);
  EXPECT_TRUE(std::isnan(h.train_loss[0]));
  EXPECT_TRUE(std::isfinite(h.train_loss[1]));

  // The thesis's literal rule: stop as soon as L_val < stop_below.
  s.min_improvement = 5e-3;
  s.patience = 100;
  s.stop_below = 1e6;
  const TrilModel early = train_tril(data, s);
  EXPECT_EQ(early.history.iterations_run, 0);
  EXPECT_TRUE(early.history.stopped_early);
}

// allow_untrained = false: the network at iteration 0 is never the one kept. The validation
// labels here are the training labels flipped, so every trained evaluation is worse than the
// untrained network's near-uniform ln 2, which the default (the thesis's rule) keeps.
TEST(TrilEarlyStoppingTest, WithoutAllowUntrainedTheInitialisationIsNeverKept) {
  Split split;
  split.train = synthetic(4, 30, 3, 2, 11);
  split.validation = synthetic(2, 30, 3, 2, 12);
  for (auto& a : split.validation.actions) a = 1 - a;
  split.test = split.train.empty_like();
  TrilSettings s = small_tril_settings();
  s.max_iterations = 1000;
  s.eval_every = 100;
  s.patience = 3;
  const TrilModel kept = train_bc(split, s);
  EXPECT_EQ(kept.history.best_iteration, 0);
  EXPECT_TRUE(kept.history.stopped_early);
  EXPECT_EQ(kept.history.iterations_run, 300);  // patience counts from the untrained reference

  s.allow_untrained = false;
  const TrilModel trained = train_bc(split, s);
  const TrilHistory& h = trained.history;
  EXPECT_GT(h.best_iteration, 0);
  ASSERT_GE(h.val_loss.size(), 2u);
  // The best of the trained evaluations, though the untrained one was lower.
  const double best_trained = *std::min_element(h.val_loss.begin() + 1, h.val_loss.end());
  EXPECT_EQ(h.best_val_loss, best_trained);
  EXPECT_LT(h.val_loss[0], best_trained);
  // Patience counts from the first trained evaluation: three more after it.
  EXPECT_EQ(h.iterations_run, 400);
  EXPECT_NE(trained.network.params(), kept.network.params());

  // K-fold over two episodes whose labels contradict each other (the second's flipped): each
  // fold's held-out loss rises with training, so the default chooses 0 steps and
  // allow_untrained = false the best trained count.
  Dataset contradicting = synthetic(2, 30, 3, 2, 13);
  for (std::size_t i = 30; i < contradicting.actions.size(); ++i)
    contradicting.actions[i] = 1 - contradicting.actions[i];
  TrilSettings k = small_tril_settings();
  k.max_iterations = 600;
  k.eval_every = 100;
  k.stopping = TrilStopping::kKFold;
  k.folds = 2;
  k.lambda = 0.0;
  const TrilHistory zero = train_tril(contradicting, k).history;
  EXPECT_EQ(zero.best_iteration, 0);
  k.allow_untrained = false;
  const TrilHistory chosen = train_tril(contradicting, k).history;
  const auto& loss = chosen.kfold_mean_val_loss;
  EXPECT_EQ(loss, zero.kfold_mean_val_loss);  // the same folds
  const auto best = std::min_element(loss.begin() + 1, loss.end()) - loss.begin();
  EXPECT_EQ(chosen.best_iteration, chosen.kfold_iterations[static_cast<std::size_t>(best)]);
  EXPECT_GT(chosen.best_iteration, 0);

  // Nothing to keep but the untrained network.
  s.max_iterations = 0;
  EXPECT_THROW(train_bc(split, s), Error);
}

TEST(TrilTest, OneEpisodeTrainsOnAnOverlappingSplit) {
  const Dataset data = synthetic(1, 60, 3, 2, 6);
  TrilSettings s = small_tril_settings();
  s.max_iterations = 300;
  const TrilModel model = train_tril(data, s);
  EXPECT_TRUE(model.history.overlapping_split);
  EXPECT_EQ(model.history.train_transitions, 60);
  EXPECT_EQ(model.history.validation_transitions, 60);
}

// --- reproducibility and files --------------------------------------------------------------

TEST(TrilTest, ReproducibleWithASeed) {
  const Dataset data = synthetic(6, 30, 3, 2, 7);
  TrilSettings s = small_tril_settings();
  s.max_iterations = 300;
  s.eval_every = 100;
  const TrilModel a = train_tril(data, s), b = train_tril(data, s);
  EXPECT_EQ(a.network.params(), b.network.params());
  EXPECT_EQ(a.history.val_loss, b.history.val_loss);
  EXPECT_EQ(a.normalizer.mean, b.normalizer.mean);
  s.seed = 1;
  const TrilModel c = train_tril(data, s);
  EXPECT_NE(a.network.params(), c.network.params());
}

// Online selection (train_tril's `selection`, not batch): a scripted score that peaks at 400 and
// ties at 600 keeps the later of the tied checkpoints, whose weights are a fixed run's of that
// length; its validation loss and best_iteration say which; other stopping rules are refused.
TEST(TrilTest, OnlineSelectionKeepsTheBestScoredCheckpoint) {
  const Split split = split_episodes(synthetic(6, 30, 3, 2, 7), {0.7, 0});
  TrilSettings s = small_tril_settings();
  s.stopping = TrilStopping::kFixed;
  s.max_iterations = 700;
  s.eval_every = 100;
  const std::map<int, double> script = {{200, 1}, {400, 5}, {600, 5}, {700, 2}};
  int calls = 0;
  std::vector<nn::Vector<float>> seen;
  QSelection selection{200, [&](const nn::Network<float>& net, const nn::Normalizer&) {
                         seen.push_back(net.params());
                         const int iteration = (++calls == 4) ? 700 : 200 * calls;
                         return QSelectionScore{script.at(iteration), 10};
                       }};
  for (bool bc : {true, false}) {
    calls = 0;
    seen.clear();
    s.lambda = bc ? 0.0 : 1.4;
    const TrilModel m = bc ? train_bc(split, s, selection) : train_tril(split, s, selection);
    const TrilHistory& h = m.history;
    EXPECT_EQ(h.selection.steps, (std::vector<int64_t>{200, 400, 600, 700}));  // and the last
    EXPECT_EQ(h.selection.scores, (std::vector<double>{1, 5, 5, 2}));
    EXPECT_EQ(h.selection.selected_step, 600);  // ties to the later
    EXPECT_EQ(h.best_iteration, 600);
    EXPECT_EQ(h.selection.env_steps, 40);
    EXPECT_EQ(h.iterations_run, 700);
    EXPECT_EQ(h.best_val_loss, h.val_loss[6]);  // the evaluation at 600
    EXPECT_EQ(m.network.params(), seen[2]);
    TrilSettings fixed = s;
    fixed.max_iterations = 600;
    const TrilModel f = bc ? train_bc(split, fixed) : train_tril(split, fixed);
    EXPECT_EQ(m.network.params(), f.network.params());
    EXPECT_FALSE(f.history.selected());
    // The record survives a model file.
    const auto path = std::filesystem::temp_directory_path() / "tril_online_selection.h5";
    save_tril(path, m);
    const TrilHistory back = load_tril(path).history;
    EXPECT_EQ(back.selection.steps, h.selection.steps);
    EXPECT_EQ(back.selection.scores, h.selection.scores);
    EXPECT_EQ(back.selection.selected_step, 600);
    EXPECT_EQ(back.selection.env_steps, 40);
    std::filesystem::remove(path);
  }
  for (TrilStopping other : {TrilStopping::kValidation, TrilStopping::kKFold}) {
    TrilSettings v = s;
    v.stopping = other;
    EXPECT_THROW(train_tril(split, v, selection), Error);
  }
}

// stopping = "kfold": the step count with the lowest mean held-out-fold loss, then that many steps
// on every episode (the same network as a fixed run of that length on all of them).
TEST(TrilTest, KFoldChoosesTheStepCountAndTrainsOnEveryEpisode) {
  const Dataset data = synthetic(6, 30, 3, 2, 7);
  TrilSettings s = small_tril_settings();
  s.max_iterations = 600;
  s.eval_every = 100;
  s.stopping = TrilStopping::kKFold;
  s.folds = 3;
  const TrilModel m = train_tril(data, s);
  const TrilHistory& h = m.history;
  EXPECT_EQ(h.kfold_unit, "episodes");
  EXPECT_EQ(h.kfold_folds, 3);
  EXPECT_EQ(h.kfold_iterations, (std::vector<int64_t>{0, 100, 200, 300, 400, 500, 600}));
  ASSERT_EQ(h.kfold_mean_val_loss.size(), 7u);
  const auto best = std::min_element(h.kfold_mean_val_loss.begin(), h.kfold_mean_val_loss.end()) -
                    h.kfold_mean_val_loss.begin();
  EXPECT_EQ(h.best_iteration, h.kfold_iterations[static_cast<std::size_t>(best)]);
  EXPECT_GT(h.best_iteration, 0);  // the task is learnable: training beats the initialisation
  EXPECT_EQ(h.iterations_run, h.best_iteration);
  EXPECT_TRUE(h.overlapping_split);
  EXPECT_EQ(h.train_transitions, data.num_transitions());
  EXPECT_DOUBLE_EQ(h.best_val_loss, h.kfold_mean_val_loss[static_cast<std::size_t>(best)]);
  EXPECT_LT(h.kfold_mean_val_loss[static_cast<std::size_t>(best)], h.kfold_mean_val_loss[0]);
  Split all;
  all.train = data;
  all.validation = data;
  all.test = data.empty_like();
  all.overlapping = true;
  TrilSettings fixed = s;
  fixed.stopping = TrilStopping::kFixed;
  fixed.max_iterations = h.best_iteration;
  EXPECT_EQ(train_tril(all, fixed).network.params(), m.network.params());
  EXPECT_EQ(m.settings.stopping, TrilStopping::kKFold);
  // The pipeline's split form folds train ∪ validation: the same folds of the same episodes.
  const Split own = split_episodes(data, {s.train_fraction, s.seed});
  const TrilModel from_split = train_tril(own, s);
  EXPECT_EQ(from_split.history.kfold_folds, 3);
  EXPECT_EQ(from_split.history.train_transitions, data.num_transitions());
  // Fewer episodes than folds: leave one episode out. One episode: contiguous blocks of it.
  s.folds = 10;
  EXPECT_EQ(train_tril(data, s).history.kfold_folds, 6);
  const TrilModel one = train_tril(data.first_n_episodes(1), s);
  EXPECT_EQ(one.history.kfold_unit, "blocks");
  EXPECT_EQ(one.history.kfold_folds, 10);
  // The record survives the model file.
  const auto path = std::filesystem::temp_directory_path() / "batchirl_tril_kfold.h5";
  save_tril(path, m);
  const TrilModel back = load_tril(path);
  EXPECT_EQ(back.history.kfold_unit, "episodes");
  EXPECT_EQ(back.history.kfold_iterations, h.kfold_iterations);
  EXPECT_EQ(back.history.kfold_mean_val_loss, h.kfold_mean_val_loss);
  std::filesystem::remove(path);
  // kfold_select = "top1": the count with the best mean held-out action match (the earliest).
  s.folds = 3;
  s.kfold_select = KFoldSelect::kTop1;
  const TrilModel by_top1 = train_tril(data, s);
  const auto& t1 = by_top1.history.kfold_mean_val_top1;
  ASSERT_EQ(t1.size(), 7u);
  EXPECT_EQ(by_top1.history.kfold_mean_val_loss, h.kfold_mean_val_loss);  // the same folds
  const auto top = std::max_element(t1.begin(), t1.end()) - t1.begin();
  EXPECT_EQ(by_top1.history.best_iteration, h.kfold_iterations[static_cast<std::size_t>(top)]);
  s.folds = 1;
  EXPECT_THROW(train_tril(data, s), Error);
}

// The pipeline hands TRIL its own split: training on it is training on those episodes (the same
// as TRIL's own split of the same seed), and another split gives another model.
TEST(TrilTest, TrainsOnTheSplitItIsGiven) {
  const Dataset data = synthetic(6, 30, 3, 2, 7);
  TrilSettings s = small_tril_settings();
  s.max_iterations = 200;
  s.eval_every = 100;
  const Split own = split_episodes(data, {s.train_fraction, s.seed});
  const TrilModel a = train_tril(data, s), b = train_tril(own, s);
  EXPECT_EQ(a.network.params(), b.network.params());
  EXPECT_EQ(b.history.train_transitions, own.train.num_transitions());
  const Split other = split_episodes(data, {s.train_fraction, 99});
  ASSERT_NE(other.validation_episodes, own.validation_episodes);
  const TrilModel c = train_tril(other, s);
  EXPECT_NE(a.network.params(), c.network.params());
  EXPECT_FALSE(train_bc(own, s).has_transition_head());
}

TEST(TrilTest, SaveLoadGivesIdenticalOutputs) {
  const Dataset data = synthetic(6, 30, 3, 3, 8);
  TrilSettings s = small_tril_settings();
  s.max_iterations = 300;
  s.eval_every = 100;
  s.transition_loss = TransitionLoss::kGaussianNll;
  s.seed = 12345678901234ull;
  const TrilModel model = train_tril(data, s);
  testing::TempDir dir;
  const auto path = dir / "tril.h5";
  save_tril(path, model);
  const TrilModel back = load_tril(path);
  EXPECT_EQ(back.network.params(), model.network.params());
  EXPECT_EQ(back.network.architecture(), model.network.architecture());
  EXPECT_EQ(settings_to_json(back.settings), settings_to_json(model.settings));
  EXPECT_EQ(back.obs_dim, 3);
  EXPECT_EQ(back.num_actions, 3);
  EXPECT_EQ(back.normalizer.mean, model.normalizer.mean);
  EXPECT_EQ(back.normalizer.std, model.normalizer.std);
  EXPECT_EQ(back.normalizer.clip, model.normalizer.clip);
  EXPECT_EQ(back.history.val_loss, model.history.val_loss);
  EXPECT_EQ(back.history.iterations, model.history.iterations);
  EXPECT_TRUE(std::isnan(back.history.train_loss[0]));
  EXPECT_EQ(back.history.best_iteration, model.history.best_iteration);

  RowMatrixF p1, p2;
  TrilPolicy(model).probabilities(data.observations, p1);
  TrilPolicy(back).probabilities(data.observations, p2);
  EXPECT_EQ(p1, p2);
  RowMatrixD f1, f2;
  TrilFeatures(model).features(data.observations, data.actions, f1);
  TrilFeatures(back).features(data.observations, data.actions, f2);
  EXPECT_EQ(f1, f2);
  EXPECT_EQ(model.predict_next_state(data.observations, data.actions),
            back.predict_next_state(data.observations, data.actions));

  // A model file that is not a TRIL model, and a missing file.
  nn::save_model<float>(dir / "other.h5", model.network);
  EXPECT_THROW(load_tril(dir / "other.h5"), Error);
  EXPECT_THROW(load_tril(dir / "missing.h5"), Error);
}

// --- bad input ------------------------------------------------------------------------------

void expect_error_naming(const std::function<void()>& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no error for " << field;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(TrilTest, BadSettingsAndDataRaiseErrorsNamingTheField) {
  const Dataset data = synthetic(3, 10, 3, 2, 9);
  auto with = [&](auto change) {
    TrilSettings s = small_tril_settings();
    change(s);
    return [s, &data] { train_tril(data, s); };
  };
  expect_error_naming(with([](TrilSettings& s) { s.lambda = -1; }), "lambda");
  expect_error_naming(with([](TrilSettings& s) { s.lambda = std::nan(""); }), "lambda");
  expect_error_naming(with([](TrilSettings& s) { s.batch_size = 0; }), "batch_size");
  expect_error_naming(with([](TrilSettings& s) { s.eval_every = 0; }), "eval_every");
  expect_error_naming(with([](TrilSettings& s) { s.patience = 0; }), "patience");
  expect_error_naming(with([](TrilSettings& s) { s.feature_dim = 0; }), "feature_dim");
  expect_error_naming(with([](TrilSettings& s) { s.hidden = {8, -1}; }), "hidden");
  expect_error_naming(with([](TrilSettings& s) { s.adam.lr = 0; }), "adam.lr");
  expect_error_naming(with([](TrilSettings& s) { s.train_fraction = 1.5; }), "train_fraction");
  expect_error_naming(with([](TrilSettings& s) { s.min_improvement = -1; }), "min_improvement");

  expect_error_naming([&] { train_tril(data.empty_like()); }, "empty");
  Dataset continuous = testing::toy_dataset(ActionKind::kContinuous);
  expect_error_naming([&] { train_tril(continuous); }, "action_kind");
  Dataset wide = data;
  wide.next_observations.conservativeResize(Eigen::NoChange, 4);
  expect_error_naming([&] { train_tril(wide); }, "next_observations");
  Dataset short_actions = data;
  short_actions.actions.pop_back();
  expect_error_naming([&] { train_tril(short_actions); }, "actions");
  Dataset bad_action = data;
  bad_action.actions[4] = 7;
  EXPECT_THROW(train_tril(bad_action), Error);

  const TrilModel model = [&] {
    TrilSettings s = small_tril_settings();
    s.max_iterations = 0;
    return train_tril(data, s);
  }();
  RowMatrixF probs;
  expect_error_naming(
      [&] { TrilPolicy(model).probabilities(data.observations.leftCols(2), probs); }, "columns");

  nlohmann::json j = settings_to_json(TrilSettings{});
  EXPECT_EQ(settings_to_json(settings_from_json<TrilSettings>(j, "tril")), j);
  j["lamda"] = 1.0;
  expect_error_naming([&] { settings_from_json<TrilSettings>(j, "tril"); }, "lamda");
  j = settings_to_json(TrilSettings{});
  j["batch_size"] = "64";
  expect_error_naming([&] { settings_from_json<TrilSettings>(j, "tril"); }, "batch_size");
  j = settings_to_json(TrilSettings{});
  j["lambda"] = -2;
  expect_error_naming([&] { settings_from_json<TrilSettings>(j, "tril"); }, "lambda");
  j = settings_to_json(TrilSettings{});
  j["transition_loss"] = "huber";
  expect_error_naming([&] { settings_from_json<TrilSettings>(j, "tril"); }, "transition_loss");
}

// --- CartPole with a hand policy --------------------------------------------------------------

using LeanPolicy = test_util::LeanCartPolePolicy;

// Top-1 match of the kept weights on the model's own validation split.
double validation_accuracy(const TrilModel& model, const Dataset& data) {
  const Split split = split_episodes(data, {model.settings.train_fraction, model.settings.seed});
  return top_k_match(TrilPolicy(model), split.validation, 1).value();
}

Dataset cartpole_demos(int episodes, uint64_t seed) {
  auto env = make_env("CartPole-v0");
  RolloutSettings rs;
  rs.episodes = episodes;
  rs.seed = seed;
  return collect_episodes(*env, LeanPolicy(), rs);
}

TEST(TrilCartPoleTest, TrilAndBcImitateTheHandPolicyFromTenEpisodes) {
  const Dataset data = cartpole_demos(10, 0);
  const Dataset test = cartpole_demos(10, 1000);
  TrilSettings s;  // thesis network, fewer iterations
  s.max_iterations = 1500;
  s.eval_every = 500;
  s.adam.lr = 1e-3;
  const TrilModel tril = train_tril(data, s);
  const TrilModel bc = train_bc(data, s);
  EXPECT_GT(validation_accuracy(tril, data), 0.9);
  EXPECT_GT(validation_accuracy(bc, data), 0.9);
  EXPECT_GT(top_k_match(TrilPolicy(tril), test, 1).value(), 0.9);
  EXPECT_GT(top_k_match(TrilPolicy(bc), test, 1).value(), 0.9);
}

// Measurement for the report (slow: thesis defaults, 50 000 iterations max). Run with
// --gtest_also_run_disabled_tests --gtest_filter='*TrilCartPoleTest.DISABLED_Report*'.
TEST(TrilCartPoleTest, DISABLED_ReportTrilVsBcAccuracy) {
  const Dataset test = cartpole_demos(20, 5000);
  auto env = make_env("CartPole-v0");
  for (int episodes : {1, 10}) {
    for (uint64_t seed : {0, 1, 2}) {
      const Dataset data = cartpole_demos(episodes, 100 * seed);
      for (double lambda : {1.4, 0.0}) {
        TrilSettings s;
        s.lambda = lambda;
        s.seed = seed;
        const TrilModel m = train_tril(data, s);
        const TrilPolicy pi(m);
        RolloutSettings rs;
        rs.episodes = 20;
        rs.seed = 9000;
        const double ret = rollout_returns(*env, pi, rs).mean;
        std::printf(
            "episodes %2d seed %llu %-4s: val acc %.4f (best it %lld of %lld, %d val transitions%s)"
            "  test acc %.4f  return %.1f\n",
            episodes, static_cast<unsigned long long>(seed), pi.name().c_str(),
            validation_accuracy(m, data), static_cast<long long>(m.history.best_iteration),
            static_cast<long long>(m.history.iterations_run), m.history.validation_transitions,
            m.history.overlapping_split ? ", = train" : "", top_k_match(pi, test, 1).value(), ret);
      }
    }
  }
}

}  // namespace
}  // namespace batchirl::il
