#include "batchirl/rl/trpo_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"
#include "batchirl/data/test_util.h"
#include "batchirl/nn/gradcheck.h"

namespace batchirl::rl {
namespace {

struct Fixture {
  TrpoPolicyModel model;
  RowMatrixD x;
  ActionBatch actions;
  Eigen::VectorXd adv;
};

// A small model with parameters drawn wide (the normc(0.01) head would make every output ≈ 0,
// hiding wrong terms), a batch of 7 observations, actions and advantages.
Fixture make_fixture(bool gaussian, uint64_t seed) {
  const ActionSpace space = gaussian ? ActionSpace::box(2, -1, 1) : ActionSpace::discrete(3);
  Fixture f{TrpoPolicyModel(space, 3, {6, 5}, -0.3, seed), RowMatrixD(7, 3), {}, {}};
  Pcg64 rng(seed + 100);
  Eigen::VectorXd theta(f.model.num_params());
  for (auto& t : theta) t = 0.6 * rng.normal();
  f.model.set_params(theta);
  for (Eigen::Index i = 0; i < f.x.size(); ++i) f.x.data()[i] = rng.normal();
  f.adv.resize(7);
  for (auto& a : f.adv) a = rng.normal();
  if (gaussian) {
    f.actions.kind = ActionKind::kContinuous;
    f.actions.values.resize(7, 2);
    for (Eigen::Index i = 0; i < 14; ++i)
      f.actions.values.data()[i] = static_cast<float>(rng.normal());
  } else {
    for (int i = 0; i < 7; ++i) f.actions.indices.push_back(static_cast<int32_t>(rng.below(3)));
  }
  return f;
}

Eigen::VectorXd random_direction(Eigen::Index n, uint64_t seed) {
  Pcg64 rng(seed);
  Eigen::VectorXd v(n);
  for (auto& e : v) e = rng.normal();
  return v;
}

class TrpoPolicyKinds : public ::testing::TestWithParam<bool> {};

TEST_P(TrpoPolicyKinds, JvpMatchesFiniteDifferencesOfTheOutputs) {
  Fixture f = make_fixture(GetParam(), 1);
  const Eigen::VectorXd theta = f.model.params();
  const Eigen::VectorXd v = random_direction(theta.size(), 2);
  Eigen::VectorXd ls_dir;
  const RowMatrixD jv = f.model.jvp(f.x, v, &ls_dir);
  const double h = 1e-6;
  f.model.set_params(theta + h * v);
  const TrpoDist up = f.model.dist(f.x);
  f.model.set_params(theta - h * v);
  const TrpoDist down = f.model.dist(f.x);
  const RowMatrixD numeric = (up.out - down.out) / (2 * h);
  EXPECT_LT((numeric - jv).cwiseAbs().maxCoeff(), 1e-7 * (1 + jv.cwiseAbs().maxCoeff()));
  if (GetParam()) {
    EXPECT_LT(((up.log_std - down.log_std) / (2 * h) - ls_dir).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST_P(TrpoPolicyKinds, SurrogateGradientMatchesFiniteDifferences) {
  Fixture f = make_fixture(GetParam(), 3);
  // Old log-probabilities of a different policy, so that the ratios are not all 1.
  const Eigen::VectorXd theta = f.model.params();
  f.model.set_params(theta + 0.1 * random_direction(theta.size(), 4));
  const Eigen::VectorXd old_lp = f.model.log_prob(f.model.dist(f.x), f.actions);
  f.model.set_params(theta);
  Eigen::VectorXd grad;
  f.model.surrogate(f.x, f.actions, f.adv, old_lp, &grad);
  Eigen::VectorXd p = theta;
  nn::testing::expect_gradient(
      [&] {
        f.model.set_params(p);
        return f.model.surrogate(f.x, f.actions, f.adv, old_lp);
      },
      p.data(), grad.data(), p.size(), "surrogate");
}

TEST_P(TrpoPolicyKinds, KlIsZeroAtOldAndItsGradientMatchesFiniteDifferences) {
  Fixture f = make_fixture(GetParam(), 5);
  const TrpoDist old = f.model.dist(f.x);
  Eigen::VectorXd grad0;
  EXPECT_NEAR(f.model.kl(f.x, old, &grad0), 0.0, 1e-14);
  EXPECT_LT(grad0.cwiseAbs().maxCoeff(), 1e-12);  // a minimum: no first-order term
  Eigen::VectorXd p = f.model.params() + 0.2 * random_direction(f.model.num_params(), 6);
  f.model.set_params(p);
  Eigen::VectorXd grad;
  EXPECT_GT(f.model.kl(f.x, old, &grad), 1e-4);
  nn::testing::expect_gradient(
      [&] {
        f.model.set_params(p);
        return f.model.kl(f.x, old);
      },
      p.data(), grad.data(), p.size(), "kl");
}

// F·v against the Hessian of the mean KL at θ_old along v, taken two independent ways: central
// differences of the analytic KL gradient (checked above), and the KL values alone
// (KL(θ_old + εv) ≈ ½ε² vᵀFv).
TEST_P(TrpoPolicyKinds, FisherVectorProductMatchesTheHessianOfKl) {
  Fixture f = make_fixture(GetParam(), 7);
  const Eigen::VectorXd theta = f.model.params();
  const TrpoDist old = f.model.dist(f.x);
  double worst = 0;
  for (uint64_t s = 0; s < 3; ++s) {
    const Eigen::VectorXd v = random_direction(theta.size(), 10 + s);
    f.model.set_params(theta);
    const Eigen::VectorXd fv = f.model.fisher_vector_product(f.x, v);
    const double h = 1e-5;
    Eigen::VectorXd g_up, g_down;
    f.model.set_params(theta + h * v);
    f.model.kl(f.x, old, &g_up);
    f.model.set_params(theta - h * v);
    f.model.kl(f.x, old, &g_down);
    const Eigen::VectorXd numeric = (g_up - g_down) / (2 * h);
    const double err = (numeric - fv).norm() / fv.norm();
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-6) << "direction " << s;
    const double eps = 1e-4;
    f.model.set_params(theta + eps * v);
    const double quad = 2 * f.model.kl(f.x, old) / (eps * eps);
    EXPECT_NEAR(quad, v.dot(fv), 1e-3 * std::abs(v.dot(fv))) << "direction " << s;
    EXPECT_GT(v.dot(fv), 0);  // F is positive semi-definite
  }
  RecordProperty("fvp_relative_error", std::to_string(worst));
  std::printf("[ fvp vs finite differences of the KL gradient: max relative error %.2e ]\n", worst);
}

// The float Policy snapshot acts with the same distribution as the double model.
TEST_P(TrpoPolicyKinds, PolicySnapshotAgreesWithTheModel) {
  Fixture f = make_fixture(GetParam(), 9);
  const std::shared_ptr<Policy> policy = f.model.policy(std::nullopt);
  const RowMatrixF obs = f.x.cast<float>();
  const TrpoDist d = f.model.dist(obs.cast<double>());
  const Eigen::VectorXd lp = f.model.log_prob(d, f.actions);
  std::vector<double> lp_policy;
  policy->log_prob(obs, f.actions, lp_policy);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(lp_policy[i], lp[i], 1e-4) << i;
  if (!GetParam()) {
    RowMatrixF probs;
    policy->probabilities(obs, probs);
    EXPECT_LT((probs.cast<double>() - d.probs).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_EQ(policy->num_actions(), 3);
  } else {
    EXPECT_TRUE(policy->action_space().is_box());
  }
}

// Saved and loaded back, the policy acts exactly as the snapshot it was saved from: the same
// log-probabilities and the same sampled actions for the same draws, with the normaliser applied
// (a normaliser far from the identity, so dropping it would change everything).
TEST_P(TrpoPolicyKinds, SavedPolicyLoadsBackIdentically) {
  batchirl::testing::TempDir dir;
  Fixture f = make_fixture(GetParam(), 13);
  const nn::Normalizer norm = nn::make_normalizer({0.5, -1.0, 2.0}, {2.0, 0.5, 3.0});
  const std::shared_ptr<Policy> snapshot = f.model.policy(norm);
  save_trpo_policy(dir / "p.h5", f.model, norm, R"({"iteration": 7})");
  const std::shared_ptr<Policy> loaded = load_trpo_policy(dir / "p.h5");
  EXPECT_EQ(loaded->name(), GetParam() ? "gaussian" : "categorical");
  EXPECT_EQ(loaded->obs_dim(), 3);
  const RowMatrixF obs = (3 * f.x).cast<float>();
  std::vector<double> lp_a, lp_b;
  snapshot->log_prob(obs, f.actions, lp_a);
  loaded->log_prob(obs, f.actions, lp_b);
  ASSERT_EQ(lp_a.size(), lp_b.size());
  for (std::size_t i = 0; i < lp_a.size(); ++i) EXPECT_EQ(lp_a[i], lp_b[i]) << i;
  // Without the normaliser the log-probabilities differ: the test above can see it.
  std::vector<double> lp_plain;
  f.model.policy(std::nullopt)->log_prob(obs, f.actions, lp_plain);
  double diff = 0;
  for (std::size_t i = 0; i < lp_a.size(); ++i) diff += std::abs(lp_plain[i] - lp_a[i]);
  EXPECT_GT(diff, 1e-3);
  Pcg64 r1(5), r2(5);
  ActionBatch a1, a2;
  snapshot->act(obs, &r1, a1);
  loaded->act(obs, &r2, a2);
  EXPECT_EQ(a1.indices, a2.indices);
  EXPECT_EQ(a1.values, a2.values);
  // The double model and normaliser come back exactly (for resuming).
  TrpoPolicyModel other(GetParam() ? ActionSpace::box(2, -1, 1) : ActionSpace::discrete(3), 3,
                        {6, 5}, -0.3, 99);
  std::optional<nn::Normalizer> back;
  load_trpo_model(dir / "p.h5", other, back);
  EXPECT_EQ(other.params(), f.model.params());
  ASSERT_TRUE(back);
  EXPECT_EQ(back->mean, norm.mean);
  EXPECT_EQ(back->std, norm.std);
  // A model of another shape is refused with the file named.
  TrpoPolicyModel wrong(GetParam() ? ActionSpace::box(2, -1, 1) : ActionSpace::discrete(3), 3, {4},
                        -0.3, 1);
  EXPECT_THROW(load_trpo_model(dir / "p.h5", wrong, back), Error);
}

INSTANTIATE_TEST_SUITE_P(Trpo, TrpoPolicyKinds, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "Gaussian" : "Categorical"; });

// Closed forms: KL(N(0,1) ‖ N(1,2²)) = log 2 + (1 + 1)/8 − 1/2; categorical by hand.
TEST(TrpoPolicy, KlAndEntropyMatchClosedForms) {
  TrpoDist a, b;
  a.out = RowMatrixD::Zero(1, 1);
  a.log_std = Eigen::VectorXd::Zero(1);
  b.out = RowMatrixD::Ones(1, 1);
  b.log_std = Eigen::VectorXd::Constant(1, std::log(2.0));
  EXPECT_NEAR(TrpoPolicyModel::mean_kl(a, b), std::log(2.0) + 0.25 - 0.5, 1e-12);
  EXPECT_NEAR(TrpoPolicyModel::mean_entropy(a),
              0.5 * std::log(2 * std::numbers::pi * std::numbers::e), 1e-12);
  TrpoDist p, q;
  p.out = RowMatrixD(1, 2);
  p.out << 0, 0;  // (1/2, 1/2)
  p.probs = RowMatrixD::Constant(1, 2, 0.5);
  q.out = RowMatrixD(1, 2);
  q.out << std::log(3.0), 0;  // (3/4, 1/4)
  q.probs = RowMatrixD(1, 2);
  q.probs << 0.75, 0.25;
  EXPECT_NEAR(TrpoPolicyModel::mean_kl(p, q),
              0.5 * std::log(0.5 / 0.75) + 0.5 * std::log(0.5 / 0.25), 1e-12);
  EXPECT_NEAR(TrpoPolicyModel::mean_entropy(p), std::log(2.0), 1e-12);
}

// A model file of another kind is not taken for a TRPO policy.
TEST(TrpoPolicy, LoadRefusesAFileOfAnotherKind) {
  batchirl::testing::TempDir dir;
  TrpoPolicyModel model(ActionSpace::discrete(2), 2, {3}, 0.0, 1);
  nn::save_model(dir / "q.h5", model.network(), nn::ModelExtras{std::nullopt, R"({"kind":"dqn"})"});
  try {
    load_trpo_policy(dir / "q.h5");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("kind is not 'trpo'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace batchirl::rl
