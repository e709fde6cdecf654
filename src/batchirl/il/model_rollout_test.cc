#include "batchirl/il/model_rollout.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/il/test_util.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl::il {
namespace {

class ModelRolloutTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    TrilSettings s;
    s.hidden = {16};
    s.feature_dim = 8;
    s.max_iterations = 300;
    s.eval_every = 100;
    data_ = new Dataset(fixtures::synthetic(4, 30, 3, 2, 1));
    model_ = new TrilModel(train_tril(*data_, s));
    phi_ = new TrilFeatures(*model_);
  }
  static void TearDownTestSuite() {
    delete phi_;
    delete model_;
    delete data_;
  }
  static RowMatrixF starts() { return data_->observations.topRows(2); }
  static Dataset* data_;
  static TrilModel* model_;
  static TrilFeatures* phi_;
};
Dataset* ModelRolloutTest::data_ = nullptr;
TrilModel* ModelRolloutTest::model_ = nullptr;
TrilFeatures* ModelRolloutTest::phi_ = nullptr;

// φ = [(h+1)/2, onehot(a)]: the one-hot block sums to Σ_{t<H} γ^t when nothing halts.
TEST_F(ModelRolloutTest, UnhaltedMassIsTheDiscountedHorizon) {
  const RandomPolicy uniform(3, 2);
  ModelRolloutSettings s;
  s.rollouts = 16;
  const ModelRolloutResult r =
      model_feature_expectations(*model_, *phi_, uniform, starts(), data_->observations, s);
  const int horizon = static_cast<int>(std::ceil(std::log(s.tail) / std::log(s.gamma)));
  EXPECT_EQ(horizon, 688);  // γ^t < 1e-3 at γ 0.99
  const double mass = (1 - std::pow(s.gamma, horizon)) / (1 - s.gamma);
  EXPECT_NEAR(r.mu.tail(2).sum(), mass, 1e-9 * mass);
  EXPECT_DOUBLE_EQ(r.mean_length, horizon);
  EXPECT_EQ(r.halted_share, 0.0);
  // The uniform policy splits it about evenly between the two actions.
  EXPECT_NEAR(r.mu(phi_->dim() - 2) / mass, 0.5, 0.05);
}

// Two steps (tail between γ² and γ): μ = φ(s0, a) + γ φ(model(s0, a), a) exactly.
TEST_F(ModelRolloutTest, ImaginedStatesAreTheModelsPredictions) {
  const test_util::ConstantPolicy always1(3, 2, 1);
  ModelRolloutSettings s;
  s.rollouts = 1;
  s.tail = std::pow(s.gamma, 1.5);
  const RowMatrixF s0 = data_->observations.topRows(1);
  const ModelRolloutResult r =
      model_feature_expectations(*model_, *phi_, always1, s0, data_->observations, s);
  const std::vector<int32_t> a{1};
  RowMatrixD f0, f1;
  phi_->features(s0, a, f0);
  phi_->features(model_->predict_next_state(s0, a), a, f1);
  const Eigen::VectorXd expected = (f0.row(0) + s.gamma * f1.row(0)).transpose();
  EXPECT_LT((r.mu - expected).norm(), 1e-6);
  EXPECT_EQ(r.mu(phi_->dim() - 2), 0.0);  // action 0 never taken
}

// The support test: a tiny distance halts every rollout after its first step (no imagined state
// is exactly a batch state), a huge one none.
TEST_F(ModelRolloutTest, HaltsWhereImaginedStatesLeaveTheBatch) {
  const RandomPolicy uniform(3, 2);
  ModelRolloutSettings s;
  s.rollouts = 8;
  s.halt_distance = 1e-6;
  ModelRolloutResult r =
      model_feature_expectations(*model_, *phi_, uniform, starts(), data_->observations, s);
  EXPECT_EQ(r.halted_share, 1.0);
  EXPECT_DOUBLE_EQ(r.mean_length, 1.0);
  EXPECT_NEAR(r.mu.tail(2).sum(), 1.0, 1e-9);  // φ(s0, a0) only
  s.halt_distance = 1e6;
  r = model_feature_expectations(*model_, *phi_, uniform, starts(), data_->observations, s);
  EXPECT_EQ(r.halted_share, 0.0);
}

TEST_F(ModelRolloutTest, ReproducibleWithASeed) {
  const RandomPolicy uniform(3, 2);
  ModelRolloutSettings s;
  s.rollouts = 4;
  s.seed = 3;
  const auto a = model_feature_expectations(*model_, *phi_, uniform, starts(), {}, s);
  const auto b = model_feature_expectations(*model_, *phi_, uniform, starts(), {}, s);
  EXPECT_EQ(a.mu, b.mu);
  s.seed = 4;
  const auto c = model_feature_expectations(*model_, *phi_, uniform, starts(), {}, s);
  EXPECT_NE(a.mu, c.mu);
}

TEST_F(ModelRolloutTest, ErrorsNameTheProblem) {
  const RandomPolicy uniform(3, 2);
  ModelRolloutSettings s;
  TrilSettings bc;
  bc.hidden = {8};
  bc.feature_dim = 4;
  bc.max_iterations = 10;
  const TrilModel no_head = train_bc(*data_, bc);
  const TrilFeatures phi_bc(no_head);
  EXPECT_THROW(model_feature_expectations(no_head, phi_bc, uniform, starts(), {}, s), Error);
  s.halt_distance = 1.0;  // halting needs the support set
  EXPECT_THROW(model_feature_expectations(*model_, *phi_, uniform, starts(), {}, s), Error);
  s = {};
  s.gamma = 1.0;
  EXPECT_THROW(model_feature_expectations(*model_, *phi_, uniform, starts(), {}, s), Error);
  s = {};
  EXPECT_THROW(model_feature_expectations(*model_, *phi_, uniform, RowMatrixF(1, 5), {}, s), Error);
}

}  // namespace
}  // namespace batchirl::il
