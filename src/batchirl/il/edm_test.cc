// EDM: the loss's gradient against finite differences and its terms against their definitions;
// one SGLD step against the gradient of LSE f; a 1-D task whose occupancy is known (the learned
// log occupancy peaks on the data, which the classification term alone does not do); the chain's
// expert action; CartPole-v1 from the committed expert; determinism, files and bad settings.
#include "batchirl/il/edm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/data/test_util.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/il/test_util.h"
#include "batchirl/methods/method.h"
#include "batchirl/nn/gradcheck.h"
#include "batchirl/rl/rollout.h"

namespace batchirl::il {
namespace {

using MatD = nn::RowMatrix<double>;
using fixtures::chain_demos;

MatD edm_matrix(Pcg64& rng, Eigen::Index rows, Eigen::Index cols) {
  MatD m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.normal();
  return m;
}

double lse_of(const Eigen::RowVectorXd& z) {
  const double m = z.maxCoeff();
  return m + std::log((z.array() - m).exp().sum());
}

TEST(EdmObjective, GradientMatchesFiniteDifferences) {
  Pcg64 rng(3);
  const MatD x = edm_matrix(rng, 5, 3), samples = edm_matrix(rng, 4, 3);
  const std::vector<int> actions = {0, 2, 1, 1, 0};
  for (double w : {0.0, 1.0, 2.5}) {
    for (bool with_samples : {true, false}) {
      EdmSettings s;
      s.hidden = {5, 4};
      s.occupancy_weight = w;
      nn::Network<double> net(edm_architecture(s, 3, 3), 7);
      EdmObjective<double> obj(s);
      const MatD q = with_samples ? samples : MatD(0, 3);
      auto f = [&] { return obj.evaluate(net, x, actions, q, false).total; };
      net.zero_grad();
      obj.evaluate(net, x, actions, q, true);
      const nn::Vector<double> g = net.grads();
      nn::testing::expect_gradient(f, net.params().data(), g.data(), net.num_params(),
                                   "w " + std::to_string(w) + (with_samples ? "" : " no samples"));
    }
  }
}

TEST(EdmObjective, TermsMatchTheirDefinitions) {
  Pcg64 rng(4);
  const MatD x = edm_matrix(rng, 6, 3), samples = edm_matrix(rng, 3, 3);
  const std::vector<int> actions = {0, 1, 1, 0, 1, 0};
  EdmSettings s;
  s.occupancy_weight = 0.7;
  nn::Network<double> net(edm_architecture(s, 3, 2), 8);
  EdmObjective<double> obj(s);
  const auto t = obj.evaluate(net, x, actions, samples, false);
  const MatD fp = net.predict(0, x), fq = net.predict(0, samples);
  double ce = 0, lp = 0, lq = 0;
  for (int i = 0; i < 6; ++i) {
    ce += (lse_of(fp.row(i)) - fp(i, actions[i])) / 6;
    lp += lse_of(fp.row(i)) / 6;
  }
  for (int i = 0; i < 3; ++i) lq += lse_of(fq.row(i)) / 3;
  EXPECT_NEAR(t.cross_entropy, ce, 1e-12);
  EXPECT_NEAR(t.delta, lq - lp, 1e-12);
  EXPECT_NEAR(t.total, ce + 0.7 * (t.delta + t.delta * t.delta), 1e-12);
}

// With no noise and one step, a sample moves by step·∇LSE f (checked by finite differences of
// the network's LSE) and is written back to its buffer row.
TEST(EdmSampler, OneNoiselessStepFollowsTheGradientOfLogSumExp) {
  EdmSettings s;
  s.hidden = {6};
  s.sgld_steps = 1;
  s.sgld_noise = 0;
  s.sgld_reinit = 0;
  s.sgld_step = 0.5;
  s.sgld_buffer_size = 5;
  nn::Network<float> net(edm_architecture(s, 2, 3), 9);
  EdmSampler sampler(s, 2, 11);
  const RowMatrixF before = sampler.buffer();
  for (Eigen::Index r = 0; r < before.rows(); ++r) {
    EXPECT_GE(before.row(r).minCoeff(), -1.0f);
    EXPECT_LE(before.row(r).maxCoeff(), 1.0f);
  }
  const RowMatrixF out = sampler.sample(net, 3);
  int moved_rows = 0;
  for (Eigen::Index b = 0; b < 3; ++b) {
    // The buffer row this sample started from is the one that now holds it.
    Eigen::Index from = -1;
    for (Eigen::Index r = 0; r < 5; ++r)
      if (sampler.buffer().row(r) == out.row(b)) from = r;
    ASSERT_GE(from, 0) << "sample " << b << " not written back";
    ++moved_rows;
    const Eigen::RowVector2d x0 = before.row(from).cast<double>();
    const double h = 1e-3;
    for (int c = 0; c < 2; ++c) {
      Eigen::RowVector2d up = x0, down = x0;
      up[c] += h;
      down[c] -= h;
      const double grad = (lse_of(net.predict(0, up.cast<float>()).cast<double>().row(0)) -
                           lse_of(net.predict(0, down.cast<float>()).cast<double>().row(0))) /
                          (2 * h);
      EXPECT_NEAR(out(b, c), x0[c] + 0.5 * grad, 2e-3) << "sample " << b << " coordinate " << c;
    }
  }
  EXPECT_EQ(moved_rows, 3);
}

// 1-D states, all in [0.2, 0.4], raw; the expert takes action 1 above 0.3. The learned log
// occupancy LSE f is higher on the data than at −0.7 and 0.9 (inside SGLD's U(−1, 1) start, where
// there is no data); with the classification term alone (w = 0) it is lower there.
Dataset interval_demos() {
  Dataset d;
  d.num_actions = 2;
  d.observations.resize(0, 1);
  d.next_observations.resize(0, 1);
  Pcg64 rng(17);
  for (int e = 0; e < 10; ++e) {
    Episode ep;
    ep.observations.resize(20, 1);
    ep.next_observations.resize(20, 1);
    for (int t = 0; t < 20; ++t) {
      ep.observations(t, 0) = static_cast<float>(rng.uniform(0.2, 0.4));
      ep.actions.push_back(ep.observations(t, 0) > 0.3f ? 1 : 0);
      ep.rewards.push_back(0.0);
    }
    ep.next_observations = ep.observations;
    ep.terminated = true;
    d.append_episode(ep);
  }
  return d;
}

double occupancy_margin(const EdmModel& m, const Dataset& data) {
  const std::vector<double> on = m.log_occupancy(data.observations);
  RowMatrixF far(2, 1);
  far << -0.7f, 0.9f;
  const std::vector<double> off = m.log_occupancy(far);
  double mean_on = 0;
  for (double v : on) mean_on += v / static_cast<double>(on.size());
  return mean_on - std::max(off[0], off[1]);
}

TEST(EdmInterval, LearnedOccupancyPeaksOnTheDataAndTheClassifierAloneDoesNot) {
  const Dataset data = interval_demos();
  const Split split = split_episodes(data, {0.8, 1});
  EdmSettings s;
  s.normalize = false;
  s.steps = 3000;
  const EdmModel m = train_edm(split, s, 5);
  EdmSettings bc = s;
  bc.occupancy_weight = 0;
  const EdmModel alone = train_edm(split, bc, 5);
  const double margin = occupancy_margin(m, split.train),
               bc_margin = occupancy_margin(alone, split.train);
  // Seeds 1-6 gave margins 1.1-8.1 with the occupancy term and −106 to −197 without it (the
  // classifier's logits, and so LSE, grow away from the data).
  EXPECT_GT(margin, 0.5) << "classifier alone: " << bc_margin;
  EXPECT_LT(bc_margin, 0.0);
  EXPECT_GT(m.history.val_top1.back(), 0.9);
}

TEST(EdmChain, LearnsTheExpertsAction) {
  const Split split = split_episodes(chain_demos(9), {0.7, 1});
  EdmSettings s;
  s.steps = 2000;
  const EdmModel m = train_edm(split, s, 4);
  const RowMatrixF states = RowMatrixF::Identity(4, 4).topRows(3);
  RowMatrixF greedy;
  m.greedy_policy()->probabilities(states, greedy);
  for (int st = 0; st < 3; ++st) EXPECT_EQ(greedy(st, 1), 1.0f) << "state " << st;
  EXPECT_EQ(m.history.steps.back(), 2000);
}

TEST(EdmChain, SameSeedSameNetworkAndTheFileRoundTrips) {
  batchirl::testing::TempDir dir;
  const Split split = split_episodes(chain_demos(6), {0.7, 1});
  EdmSettings s;
  s.steps = 200;
  const EdmModel a = train_edm(split, s, 8), b = train_edm(split, s, 8), c = train_edm(split, s, 9);
  EXPECT_TRUE(a.network.params() == b.network.params());
  EXPECT_FALSE(a.network.params() == c.network.params());
  save_edm(dir / "edm.h5", a);
  const EdmModel back = load_edm(dir / "edm.h5");
  EXPECT_TRUE(back.network.params() == a.network.params());
  EXPECT_EQ(back.history.steps, a.history.steps);
  EXPECT_EQ(back.settings.sgld_steps, 20);
  const RowMatrixF states = RowMatrixF::Identity(4, 4);
  RowMatrixF scores;
  load_policy_file(dir / "edm.h5")->action_scores(states, scores);
  EXPECT_TRUE(scores == a.logits(states));
}

TEST(EdmSettingsTest, BadValuesAreOneLineErrorsNamingTheKey) {
  auto error_of = [](const nlohmann::json& j) -> std::string {
    try {
      settings_from_json<EdmSettings>(j, "run.toml: edm");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of({{"sgld_reinit", 1.5}}),
            "run.toml: edm.sgld_reinit: must be in [0, 1], got 1.5");
  EXPECT_EQ(error_of({{"sgld_steps", 0}}), "run.toml: edm.sgld_steps: must be > 0, got 0");
  EXPECT_EQ(error_of({{"occupancy_weight", -1.0}}),
            "run.toml: edm.occupancy_weight: must be >= 0, got -1");
  EXPECT_EQ(error_of({{"sgld_init_low", 1.0}}),
            "run.toml: edm.sgld_init_low: must be below sgld_init_high, got 1 and 1");
  EXPECT_NE(error_of({{"sgld_stpes", 1}}).find("unknown key 'sgld_stpes'"), std::string::npos);
  Split split = split_episodes(chain_demos(3), {0.7, 1});
  split.train.action_kind = ActionKind::kContinuous;
  EXPECT_THROW(train_edm(split, EdmSettings{}, 0), Error);
}

// EDM needs no next states: a split without them trains.
TEST(EdmChain, NeedsNoNextStates) {
  Split split = split_episodes(chain_demos(6), {0.7, 1});
  split.train.next_observations.resize(0, 4);
  split.validation.next_observations.resize(0, 4);
  EdmSettings s;
  s.steps = 50;
  EXPECT_NO_THROW(train_edm(split, s, 1));
}

// CartPole-v1 from the committed expert (CartPole-v0's Q-network, greedy): 3 demonstration
// episodes, the defaults (raw observations, 10 000 steps). The greedy policy's return must be near
// the expert's.
TEST(EdmCartPole, GreedyPolicyReturnIsNearTheExperts) {
  EdmSettings s;
  const EdmModel m = train_edm(fixtures::cartpole_expert_split(), s, 0);
  fixtures::expect_near_cartpole_expert(*m.greedy_policy());
  EXPECT_GT(m.history.val_top1.back(), 0.8);
}

}  // namespace
}  // namespace batchirl::il
