#include "batchirl/rl/rollout.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "batchirl/core/error.h"
#include "batchirl/eval/test_policies.h"
#include "batchirl/data/io.h"
#include "batchirl/eval/action_match.h"
#include "batchirl/eval/collect.h"

namespace batchirl {
namespace {

using LeanPolicy = test_util::LeanCartPolePolicy;

TEST(RolloutTest, LeanControllerBalancesAndRandomDoesNot) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 20;
  ReturnStats lean = rollout_returns(*env, LeanPolicy(), s);
  EXPECT_DOUBLE_EQ(lean.mean, 200.0);
  EXPECT_DOUBLE_EQ(lean.std, 0.0);
  s.stochastic = true;
  ReturnStats random = rollout_returns(*env, RandomPolicy(4, 2), s);
  EXPECT_LT(random.mean, 40.0);
  EXPECT_GT(random.mean, 10.0);
}

TEST(RolloutTest, SameSeedSameReturnsAndSeedsLineUpWithReset) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 5;
  s.seed = 42;
  s.stochastic = true;
  RandomPolicy pi(4, 2);
  EXPECT_EQ(rollout_returns(*env, pi, s).returns, rollout_returns(*env, pi, s).returns);
  // Episode k starts from reset(seed + k).
  Dataset d = collect_episodes(*env, pi, s);
  env->reset(44);
  auto o = env->observation();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(d.observations(d.episode_begin(2), i), o[i]);
}

TEST(RolloutTest, CollectKeepsGymnasiumFlagsAndChainsObservations) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 3;
  Dataset lean = collect_episodes(*env, LeanPolicy(), s);
  ASSERT_EQ(lean.num_episodes(), 3);
  for (int e = 0; e < 3; ++e) {
    EXPECT_EQ(lean.episode_length(e), 200);
    EXPECT_EQ(lean.truncated[lean.episode_end(e) - 1], 1);
    EXPECT_EQ(lean.terminated[lean.episode_end(e) - 1], 0);
    for (int64_t i = lean.episode_begin(e); i + 1 < lean.episode_end(e); ++i) {
      ASSERT_EQ(lean.next_observations.row(i), lean.observations.row(i + 1));
    }
  }
  s.stochastic = true;
  Dataset random = collect_episodes(*env, RandomPolicy(4, 2), s);
  for (int e = 0; e < 3; ++e) EXPECT_EQ(random.terminated[random.episode_end(e) - 1], 1);
}

TEST(RolloutTest, MixtureFollowsOneComponentPerEpisode) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 40;
  auto lean = std::make_shared<LeanPolicy>();
  auto random = std::make_shared<RandomPolicy>(4, 2);
  MixturePolicy mix({lean, random}, {0.5, 0.5});
  ReturnStats r = rollout_returns(*env, mix, s);
  int full = 0;
  for (double x : r.returns) full += x == 200.0;
  // Roughly half the episodes use the balancing controller; random never reaches 200.
  EXPECT_GT(full, 10);
  EXPECT_LT(full, 30);
}

TEST(RolloutTest, RejectsPolicyThatDoesNotFit) {
  auto env = make_env("MountainCar-v0");
  EXPECT_THROW(rollout_returns(*env, LeanPolicy(), RolloutSettings{}), Error);
  RolloutSettings s;
  s.episodes = 0;
  EXPECT_THROW(rollout_returns(*env, RandomPolicy(2, 3), s), Error);
}

TEST(RolloutTest, NormalizedReturn) {
  EXPECT_DOUBLE_EQ(normalized_return(110, 20, 200), 0.5);
  EXPECT_THROW(normalized_return(1, 5, 5), Error);
}

TEST(ActionMatchTest, TopKCountsRanksWithLowIndexTieBreak) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = 2;
  Dataset lean = collect_episodes(*env, LeanPolicy(), s);
  EXPECT_DOUBLE_EQ(top_k_match(LeanPolicy(), lean, 1), 1.0);
  EXPECT_DOUBLE_EQ(top_k_match(LeanPolicy(), lean, 2), 1.0);
  // Uniform scores: top-1 is action 0 by the tie rule.
  int64_t zeros = 0;
  for (int a : lean.actions) zeros += a == 0;
  EXPECT_DOUBLE_EQ(top_k_match(RandomPolicy(4, 2), lean, 1),
                   static_cast<double>(zeros) / lean.num_transitions());
  EXPECT_THROW(top_k_match(LeanPolicy(), lean, 0), Error);
}

TEST(RolloutCliTest, WritesDatasetAndRejectsBadInput) {
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / "batchirl_rollout_cli";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string cli = BATCHIRL_CLI;
  std::string out = (dir / "r.h5").string();
  ASSERT_EQ(std::system((cli + " env rollout --env Acrobot-v1 --episodes 2 --seed 3 --out " + out +
                         " > /dev/null")
                            .c_str()),
            0);
  Dataset d = load_dataset(out);
  EXPECT_EQ(d.num_episodes(), 2);
  EXPECT_EQ(d.env_id, "Acrobot-v1");
  EXPECT_EQ(d.obs_dim(), 6);
  auto code = [&](const std::string& args) {
    int status = std::system((cli + " " + args + " > /dev/null 2>&1").c_str());
    return WEXITSTATUS(status);
  };
  EXPECT_EQ(code("env rollout --env Nope-v0 --out " + (dir / "x.h5").string()), 2);
  EXPECT_EQ(
      code("env rollout --env CartPole-v0 --policy missing.h5 --out " + (dir / "x.h5").string()),
      2);
  EXPECT_EQ(code("env rollout --env CartPole-v0 --episodes 0 --out " + (dir / "x.h5").string()), 2);
  EXPECT_FALSE(fs::exists(dir / "x.h5"));
  // The main job, on a small configuration (the default one is what scripts/main runs).
  std::ofstream(dir / "small.toml") << "quiet = true\n[tril]\nmax_iterations = 500\n"
                                    << "[dsfn]\nmax_iterations = 500\n[dqn]\nmax_iterations = 300\n"
                                    << "[al]\nmax_iterations = 1\n";
  const std::string expert =
      std::string(BATCHIRL_TEST_DATA) + "/../../models/experts/CartPole-v0/model.h5";
  EXPECT_EQ(code("demo --episodes 3 --eval-episodes 5 --expert " + expert + " --config " +
                 (dir / "small.toml").string() + " --out " + (dir / "demo").string()),
            0);
  EXPECT_TRUE(fs::exists(dir / "demo" / "tril+dsfn" / "result.json"));
  EXPECT_TRUE(fs::exists(dir / "demo" / "results.csv"));
  EXPECT_EQ(code("demo --expert missing.h5 --out " + (dir / "demo2").string()), 2);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
