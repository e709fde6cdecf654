#include "batchirl/rl/trpo.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "batchirl/core/error.h"
#include "batchirl/env/env.h"
#include "batchirl/env/test_envs.h"
#include "batchirl/rl/rollout.h"

namespace batchirl::rl {
namespace {

TEST(TrpoSettings, DefaultsAreTheAuthorsAndRoundTrip) {
  const TrpoSettings s;
  EXPECT_DOUBLE_EQ(s.max_kl, 0.01);
  EXPECT_EQ(s.cg_iters, 10);
  EXPECT_DOUBLE_EQ(s.cg_damping, 0.1);
  EXPECT_DOUBLE_EQ(s.gamma, 0.995);
  EXPECT_DOUBLE_EQ(s.lam, 0.97);
  EXPECT_EQ(s.hidden, (std::vector<int>{100, 100}));
  EXPECT_EQ(s.batch_steps, 5000);
  EXPECT_TRUE(s.bootstrap_truncated);
  EXPECT_FALSE(s.vf_time_feature);
  EXPECT_NO_THROW(validate(s));
  nlohmann::json j = settings_to_json(s);
  j["max_kl"] = 0.02;
  j["hidden"] = {32};
  const TrpoSettings r = settings_from_json<TrpoSettings>(j, "run.toml: trpo");
  EXPECT_DOUBLE_EQ(r.max_kl, 0.02);
  EXPECT_EQ(r.hidden, std::vector<int>{32});
  j["max_kl"] = 0.0;
  EXPECT_THROW(settings_from_json<TrpoSettings>(j, "run.toml: trpo"), Error);
  j = settings_to_json(s);
  j["max_kll"] = 0.1;
  EXPECT_THROW(settings_from_json<TrpoSettings>(j, "run.toml: trpo"), Error);
}

// Two batches merged give the statistics of their concatenation.
TEST(TrpoRunningMeanStd, MergesBatchesExactly) {
  RowMatrixD a(3, 2), b(2, 2), all(5, 2);
  a << 1, 10, 2, 20, 4, 40;
  b << -1, 5, 7, 0;
  all << a, b;
  RunningMeanStd rs(2);
  rs.update(a);
  rs.update(b);
  EXPECT_EQ(rs.count(), 5);
  const Eigen::VectorXd mean = all.colwise().mean().transpose();
  const Eigen::VectorXd var =
      (all.rowwise() - mean.transpose()).array().square().colwise().mean().transpose();
  EXPECT_LT((rs.mean() - mean).norm(), 1e-12);
  EXPECT_LT((rs.variance() - var).norm(), 1e-12);
  const nn::Normalizer n = rs.normalizer();
  EXPECT_NEAR(n.std[0], std::sqrt(var[0]), 1e-8);
}

TrpoSettings small_settings() {
  TrpoSettings s;
  s.hidden = {16};
  s.vf_hidden = {16};
  s.batch_steps = 400;
  s.iterations = 2;
  s.seed = 3;
  return s;
}

TEST(TrpoTrainer, IsDeterministicForASeed) {
  auto run = [](uint64_t seed) {
    TrpoSettings s = small_settings();
    s.seed = seed;
    auto env = make_env("CartPole-v1");
    TrpoTrainer t(env->spec(), s);
    t.train(*env);
    return std::make_pair(t.model().params(), t.total_steps());
  };
  const auto a = run(3), b = run(3), c = run(4);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_NE(a.first, c.first);
}

// Every accepted step stays in the trust region, and the surrogate improved.
TEST(TrpoTrainer, StepsStayInsideTheTrustRegion) {
  TrpoSettings s = small_settings();
  s.iterations = 4;
  auto env = make_env("CartPole-v1");
  TrpoTrainer t(env->spec(), s);
  int accepted = 0;
  for (const TrpoIterationStats& st : t.train(*env)) {
    EXPECT_GE(st.steps, s.batch_steps);
    EXPECT_GT(st.episodes, 0);
    if (!st.step_accepted) continue;
    ++accepted;
    EXPECT_LE(st.kl, s.max_kl);
    EXPECT_GT(st.kl, 0.0);
    EXPECT_GT(st.surrogate_gain, 0.0);
  }
  EXPECT_GT(accepted, 0);
}

// The hook sees every step and its rewards are the ones optimised; the reported return stays the
// env's own.
TEST(TrpoTrainer, RewardHookReplacesTheReward) {
  TrpoSettings s = small_settings();
  s.iterations = 1;
  auto env = make_env("CartPole-v1");
  TrpoTrainer t(env->spec(), s);
  int64_t seen = 0;
  const TrpoRewardFn hook = [&](const RowMatrixF& obs, const ActionBatch& acts,
                                std::vector<double>& rewards) {
    EXPECT_EQ(obs.rows(), acts.size());
    EXPECT_EQ(static_cast<Eigen::Index>(rewards.size()), obs.rows());
    for (double r : rewards) EXPECT_EQ(r, 1.0);  // CartPole's own reward on entry
    seen += obs.rows();
    for (double& r : rewards) r = 2.5;
  };
  const TrpoIterationStats st = t.iterate(*env, hook);
  EXPECT_EQ(seen, st.steps);
  EXPECT_DOUBLE_EQ(st.mean_reward, 2.5);
  EXPECT_DOUBLE_EQ(st.mean_return, st.mean_length);  // CartPole pays 1 per step
  const TrpoRewardFn wrong = [](const RowMatrixF&, const ActionBatch&, std::vector<double>& r) {
    r.pop_back();
  };
  EXPECT_THROW(t.iterate(*env, wrong), Error);
}

void print_progress(const TrpoIterationStats& st) {
  std::printf(
      "  it %3d steps %7lld return %8.2f len %6.1f kl %.5f gain %.4f ent %.3f frac %.3f ev %.3f "
      "%.2fs\n",
      st.iteration, static_cast<long long>(st.total_steps), st.mean_return, st.mean_length, st.kl,
      st.surrogate_gain, st.entropy, st.step_fraction, st.vf_explained_variance, st.seconds);
}

// The authors' settings (2×100 tanh, max KL 0.01, γ 0.995, λ 0.97, batches of 5000 steps) solve
// CartPole-v1; training stops once a batch's mean return reaches 475 and the greedy policy
// must then hold ≥ 475 over 20 fresh episodes. Both treatments of the time limit (trpo.h).
class TrpoCartPole : public ::testing::TestWithParam<bool> {};

TEST_P(TrpoCartPole, LearnsCartPoleV1) {
  TrpoSettings s;
  s.iterations = 80;
  s.target_return = 475;
  s.seed = 0;
  if (GetParam()) {  // the time limit inside the MDP, as Ho's value function had it
    s.bootstrap_truncated = false;
    s.vf_time_feature = true;
  }
  auto env = make_env("CartPole-v1");
  TrpoTrainer t(env->spec(), s);
  const auto t0 = std::chrono::steady_clock::now();
  const auto history = t.train(*env, {}, print_progress);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RolloutSettings rs;
  rs.episodes = 20;
  rs.seed = 12345;
  const ReturnStats greedy = rollout_returns(*env, *t.policy(), rs);
  std::printf(
      "[ CartPole-v1: %zu iterations, %lld steps, %.1f s; batch return %.1f, greedy %.1f ]\n",
      history.size(), static_cast<long long>(t.total_steps()), secs, history.back().mean_return,
      greedy.mean);
  EXPECT_GE(history.back().mean_return, 475.0);
  EXPECT_GE(greedy.mean, 475.0);
}

INSTANTIATE_TEST_SUITE_P(Trpo, TrpoCartPole, ::testing::Values(false, true), [](const auto& info) {
  return info.param ? "TimeLimitInTheMdp" : "TimeLimitOutside";
});

// A continuous task: PointMass-v0 (push a 1-D mass from x₀ ~ U(−1, 1) to 0, reward −|x| for 50
// steps). Doing nothing returns −25 on average and the initial σ = 1 policy about −36; measured
// with seed 0: the batch mean passes −5 by iteration 12 and the greedy policy returns about −3
// after 40 iterations. The bound −6 is well clear of anything that has not learned to stop the
// mass at the target.
TEST(TrpoTrainer, LearnsPointMass) {
  TrpoSettings s;
  s.iterations = 25;
  s.batch_steps = 2500;
  s.seed = 0;
  batchirl::test_util::PointMassEnv env;
  TrpoTrainer t(env.spec(), s);
  const auto t0 = std::chrono::steady_clock::now();
  const auto history = t.train(env, {}, print_progress);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RolloutSettings rs;
  rs.episodes = 50;
  rs.seed = 777;
  const ReturnStats greedy = rollout_returns(env, *t.policy(), rs);
  std::printf("[ PointMass: %zu iterations, %.1f s; first batch %.2f, last %.2f, greedy %.2f ]\n",
              history.size(), secs, history.front().mean_return, history.back().mean_return,
              greedy.mean);
  EXPECT_GT(greedy.mean, -6.0);
  EXPECT_GT(history.back().mean_return, history.front().mean_return + 10);
}

// What GMMIL needs of the hook: the relabelled reward is the one optimised. On PointMass the hook
// moves the target to x = 0.5 (reward −|x − 0.5|); the greedy policy must then park the mass
// there, not at the env's own target 0.
TEST(TrpoTrainer, OptimisesTheHooksReward) {
  TrpoSettings s;
  s.iterations = 25;
  s.batch_steps = 2500;
  s.seed = 1;
  batchirl::test_util::PointMassEnv env;
  TrpoTrainer t(env.spec(), s);
  const TrpoRewardFn moved_target = [](const RowMatrixF& obs, const ActionBatch& acts,
                                       std::vector<double>& rewards) {
    // r_t = −|x_{t+1} − 0.5|, x_{t+1} recomputed from (x_t, v_t) and the clipped force.
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const double f = std::clamp(static_cast<double>(acts.values(i, 0)), -1.0, 1.0);
      const double v = obs(i, 1) + batchirl::test_util::PointMassEnv::kDt * f;
      const double x = obs(i, 0) + batchirl::test_util::PointMassEnv::kDt * v;
      rewards[i] = -std::abs(x - 0.5);
    }
  };
  const auto history = t.train(env, moved_target);
  const std::shared_ptr<Policy> policy = t.policy();
  double final_x = 0;
  const int episodes = 20;
  ActionBatch a;
  RowMatrixF o(1, 2);
  for (int k = 0; k < episodes; ++k) {
    env.reset(uint64_t{1000} + k);
    for (int step = 0; step < batchirl::test_util::PointMassEnv::kMaxSteps; ++step) {
      o << env.observation()[0], env.observation()[1];
      policy->act(o, nullptr, a);
      std::vector<float> force{std::clamp(a.values(0, 0), -1.0f, 1.0f)};
      env.step(ActionView::box(force));
    }
    final_x += env.state()[0] / episodes;
  }
  std::printf("[ PointMass with the target moved to 0.5 by the hook: mean final x %.3f ]\n",
              final_x);
  EXPECT_NEAR(final_x, 0.5, 0.15);
  // The env's own return is still what is reported, and it is worse than the env-reward run's.
  EXPECT_LT(history.back().mean_return, -8.0);
}

}  // namespace
}  // namespace batchirl::rl
