// The Box-action path end to end on the test point mass: a Gaussian policy rolls out, its
// demonstrations are recorded and round-trip through every dataset format with their action
// space, and the discrete-only IRL pipeline rejects them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/data/test_util.h"
#include "batchirl/env/test_envs.h"
#include "batchirl/eval/collect.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/rl/gaussian_policy.h"
#include "batchirl/rl/random_box_policy.h"
#include "batchirl/rl/rollout.h"

namespace batchirl {
namespace {

using test_util::PointMassEnv;

// μ(s) = gain·(−x − v), σ = std: with gain 2 it brings the mass to rest near 0.
rl::GaussianPolicy controller(float gain = 2.0f, float std = 0.3f) {
  nn::Network<float> net(rl::GaussianPolicy::architecture(2, 1));
  net.weight(0, 0) << -gain, -gain;
  net.vector("log_std") << std::log(std);
  return rl::GaussianPolicy(std::move(net));
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(PointMassEnvTest, BoxSpecAndDynamics) {
  PointMassEnv env;
  const EnvSpec& spec = env.spec();
  EXPECT_EQ(spec.action_space, ActionSpace::box(1, -1, 1));
  EXPECT_EQ(spec.num_actions, 0);
  env.reset(4);
  const double x0 = env.state()[0];
  EXPECT_LT(std::abs(x0), 1.0);
  EXPECT_EQ(env.state()[1], 0.0);
  // A force beyond the bounds is clipped, as MountainCarContinuous does.
  const float push[] = {5.0f};
  const StepResult r = env.step(ActionView::box(push));
  EXPECT_DOUBLE_EQ(env.state()[1], 0.1);
  EXPECT_DOUBLE_EQ(env.state()[0], x0 + 0.1 * 0.1);
  EXPECT_DOUBLE_EQ(r.reward, -std::abs(x0 + 0.01));
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(env.observation()[1], 0.1f);
  for (int t = 1; t < PointMassEnv::kMaxSteps - 1; ++t) {
    EXPECT_FALSE(env.step(ActionView::box(push)).truncated);
  }
  EXPECT_TRUE(env.step(ActionView::box(push)).truncated);
  // Discrete or malformed actions are one-line errors.
  EXPECT_EQ(error_of([&] { env.step(1); }), "PointMass-v0: action 1 is not one finite force");
  const float two[] = {0.5f, 0.5f};
  EXPECT_EQ(error_of([&] { env.step(ActionView::box(two)); }),
            "PointMass-v0: action [0.5, 0.5] is not one finite force");
  const float nan[] = {std::nanf("")};
  EXPECT_THROW(env.step(ActionView::box(nan)), Error);
}

TEST(BoxRolloutTest, GaussianPolicyRollsOutAndDiscreteRulesStayOut) {
  PointMassEnv env;
  RolloutSettings s;
  s.episodes = 10;
  s.seed = 5;
  const ReturnStats greedy = rollout_returns(env, controller(), s);
  const ReturnStats idle = rollout_returns(env, controller(0.0f), s);  // μ = 0: no force
  ASSERT_EQ(greedy.returns.size(), 10u);
  EXPECT_EQ(greedy.lengths, std::vector<int>(10, PointMassEnv::kMaxSteps));
  EXPECT_GT(greedy.mean, idle.mean + 5.0);
  // Greedy ignores σ; stochastic draws from it, reproducibly per seed.
  EXPECT_EQ(rollout_returns(env, controller(2.0f, 5.0f), s).returns, greedy.returns);
  s.stochastic = true;
  const ReturnStats noisy = rollout_returns(env, controller(), s);
  EXPECT_EQ(rollout_returns(env, controller(), s).returns, noisy.returns);
  EXPECT_NE(noisy.returns, greedy.returns);
  // Draws are clipped to [-1, 1]: a huge σ acts like a bang-bang controller, never an error.
  EXPECT_NO_THROW(rollout_returns(env, controller(2.0f, 1e6f), s));

  EXPECT_EQ(error_of([&] { rollout_returns(env, RandomPolicy(2, 3), s); }),
            "rollout: policy (2 obs, Discrete(3)) does not fit PointMass-v0 (2 obs, Box(-1, 1, "
            "(1,)))");
  auto cartpole = make_env("CartPole-v0");
  EXPECT_EQ(error_of([&] {
              nn::Network<float> net(rl::GaussianPolicy::architecture(4, 1));
              rollout_returns(*cartpole, rl::GaussianPolicy(std::move(net)), s);
            }),
            "rollout: policy (4 obs, Box(-inf, inf, (1,))) does not fit CartPole-v0 (4 obs, "
            "Discrete(2))");
}

TEST(BoxCollectTest, RecordsExecutedActionsAndRoundTripsEveryFormat) {
  PointMassEnv env;
  RolloutSettings s;
  s.episodes = 3;
  s.seed = 2;
  s.stochastic = true;
  const Dataset data = collect_episodes(env, controller(4.0f, 1.0f), s);
  EXPECT_EQ(data.env_id, "PointMass-v0");
  EXPECT_EQ(data.action_kind, ActionKind::kContinuous);
  EXPECT_EQ(data.num_actions, 0);
  EXPECT_EQ(data.act_dim(), 1);
  EXPECT_EQ(data.action_space(), ActionSpace::box(1, -1, 1));
  EXPECT_EQ(data.num_transitions(), 3 * PointMassEnv::kMaxSteps);
  EXPECT_TRUE(data.actions.empty());
  // Recorded as executed: inside the bounds, some at them (σ = 1 draws beyond), and replaying
  // them from the same start reproduces the observations.
  int at_bound = 0;
  for (int64_t i = 0; i < data.num_transitions(); ++i) {
    const float a = data.continuous_actions(i, 0);
    ASSERT_TRUE(a >= -1.0f && a <= 1.0f) << i;
    at_bound += std::abs(a) == 1.0f;
  }
  EXPECT_GT(at_bound, 0);
  env.reset(s.seed + 1);
  for (int64_t i = data.episode_begin(1); i < data.episode_end(1); ++i) {
    ASSERT_EQ(env.observation()[0], data.observations(i, 0)) << i;
    const float a = data.continuous_actions(i, 0);
    env.step(ActionView::box({&a, 1}));
  }
  // The same demonstrations as the rollout's return statistics.
  const ReturnStats r = rollout_returns(env, controller(4.0f, 1.0f), s);
  EXPECT_EQ(data.episode_returns(), r.returns);

  const float inf = std::numeric_limits<float>::infinity();
  testing::TempDir tmp;
  // Minari carries the bounds; D4RL and CSV have no place for them (unbounded on reading).
  for (const auto& [name, space] : {std::pair{"box.h5", ActionSpace::box(1, -inf, inf)},
                                    std::pair{"box-v0", ActionSpace::box(1, -1, 1)},
                                    std::pair{"box.csv", ActionSpace::box(1, -inf, inf)}}) {
    save_dataset(tmp / name, data);
    Dataset back = load_dataset(tmp / name);
    EXPECT_EQ(back.action_space(), space) << name << ": " << back.action_space().describe();
    back.set_action_space(data.action_space());
    testing::expect_same_dataset(back, data);
  }
}

TEST(BoxCollectTest, BatchIrlRejectsTheBoxDataset) {
  PointMassEnv env;
  RolloutSettings s;
  s.episodes = 2;
  testing::TempDir tmp;
  const std::string path = (tmp / "box.h5").string();
  save_dataset(path, collect_episodes(env, controller(), s));
  const test_util::CliRun run = test_util::run_cli(
      "irl --data " + path + " --out " + (tmp / "run").string() + " --quiet", tmp.path());
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_NE(run.output.find(path), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("discrete"), std::string::npos) << run.output;
  EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << run.output;
  EXPECT_FALSE(std::filesystem::exists(tmp / "run" / "result.json"));
}

// The uniform random policy of a Box: draws inside the bounds with the right moments, greedy is the
// centre, log-density −Σ log(high − low) inside and −inf outside; evaluate() uses it as the random
// baseline of a Box env and reports no top-k for Box held-out episodes.
TEST(BoxRandomPolicyTest, UniformDrawsAndEvaluateBaseline) {
  const RandomBoxPolicy random(2, ActionSpace::box({-1.0f, 0.0f}, {1.0f, 4.0f}));
  RowMatrixF obs = RowMatrixF::Zero(20000, 2);
  ActionBatch acts;
  Pcg64 rng(3);
  random.act(obs, &rng, acts);
  ASSERT_EQ(acts.values.rows(), 20000);
  EXPECT_GE(acts.values.col(0).minCoeff(), -1.0f);
  EXPECT_LE(acts.values.col(0).maxCoeff(), 1.0f);
  EXPECT_GE(acts.values.col(1).minCoeff(), 0.0f);
  EXPECT_LE(acts.values.col(1).maxCoeff(), 4.0f);
  EXPECT_NEAR(acts.values.col(0).cast<double>().mean(), 0.0, 0.02);
  EXPECT_NEAR(acts.values.col(1).cast<double>().mean(), 2.0, 0.04);
  random.act(obs.topRows(1), nullptr, acts);
  EXPECT_EQ(acts.values(0, 0), 0.0f);
  EXPECT_EQ(acts.values(0, 1), 2.0f);
  ActionBatch two;
  two.kind = ActionKind::kContinuous;
  two.values.resize(2, 2);
  two.values << 0.5f, 1.0f, 2.0f, 1.0f;  // the second is outside
  std::vector<double> lp;
  random.log_prob(obs.topRows(2), two, lp);
  EXPECT_DOUBLE_EQ(lp[0], -std::log(8.0));
  EXPECT_EQ(lp[1], -std::numeric_limits<double>::infinity());
  EXPECT_THROW(RandomBoxPolicy(2, ActionSpace::discrete(3)), Error);
  EXPECT_THROW(RandomBoxPolicy(2, ActionSpace::box(1, -std::numeric_limits<float>::infinity(), 1)),
               Error);
  EXPECT_TRUE(is_random_policy(*make_random_policy(2, ActionSpace::box(1, -1, 1))));
  EXPECT_TRUE(is_random_policy(*make_random_policy(2, ActionSpace::discrete(3))));

  PointMassEnv env;
  RolloutSettings s;
  s.episodes = 4;
  const Dataset heldout = collect_episodes(env, controller(), s);
  EvalSettings e;
  e.episodes = 20;
  const rl::GaussianPolicy pi = controller();
  const EvalResult r = evaluate(env, pi, &pi, &heldout, e);
  EXPECT_LT(r.random.mean, r.expert->mean);  // the controller beats uniform forces
  ASSERT_TRUE(r.normalized_return.has_value());
  EXPECT_DOUBLE_EQ(*r.normalized_return, 1.0);
  for (const TopKMatch& t : r.top_k) EXPECT_FALSE(t.match.has_value()) << t.k;
}

}  // namespace
}  // namespace batchirl
