// GMMIL on a Box-action env (Reacher-v5, MuJoCo): demonstrations of the committed TRPO expert,
// the MMD reward on [observation, action], and a short run whose true return improves.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "batchirl/core/atomic_file.h"
#include "batchirl/data/test_util.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/il/gmmil.h"
#include "batchirl/methods/method.h"

#ifndef BATCHIRL_WITH_MUJOCO
#define BATCHIRL_WITH_MUJOCO 0  // CMake defines it to 1 here when the MuJoCo envs are built
#endif

namespace batchirl::il {
namespace {

#if !BATCHIRL_WITH_MUJOCO

TEST(GmmilReacher, NotBuilt) {
  GTEST_SKIP() << "built without MuJoCo (BATCHIRL_WITH_MUJOCO off): no Reacher-v5";
}

#else

const std::filesystem::path kExpert =
    std::filesystem::path(BATCHIRL_TEST_DATA) / "../../models/experts/Reacher-v5/model.h5";

Dataset expert_demos(int episodes, uint64_t seed) {
  auto env = make_env("Reacher-v5");
  RolloutSettings rs;
  rs.episodes = episodes;
  rs.seed = seed;
  return collect_episodes(*env, *load_policy_file(kExpert), rs);
}

// The expert's demonstrations are Box data: continuous actions inside [-1, 1]², 50-step
// truncated episodes, returns near the expert's.
TEST(GmmilReacher, ExpertDemonstrationsAreBoxData) {
  const Dataset d = expert_demos(10, 0);
  EXPECT_TRUE(d.action_space().is_box());
  EXPECT_EQ(d.act_dim(), 2);
  EXPECT_EQ(d.num_episodes(), 10);
  EXPECT_EQ(d.num_transitions(), 500);
  EXPECT_LE(d.continuous_actions.cwiseAbs().maxCoeff(), 1.0f);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(d.truncated[d.episode_end(k) - 1], 1);
    EXPECT_EQ(d.terminated[d.episode_end(k) - 1], 0);
  }
  double total = 0;
  for (double r : d.episode_returns()) total += r;
  EXPECT_GT(total / 10, -8.0);  // the committed expert scores about -4 (models/experts/README.md)
}

// A short GMMIL run on 20 expert episodes: the policy starts with σ = 1 (a return near a random
// policy's, mostly control cost) and the MMD reward alone makes its true return rise.
TEST(GmmilReacher, ShortRunImprovesTheTrueReturn) {
  batchirl::testing::TempDir dir;
  const Dataset demos = expert_demos(20, 0);
  GmmilSettings s;
  s.iterations = 15;
  s.quiet = true;
  s.eval_episodes = 20;
  s.trpo.batch_steps = 1000;
  s.trpo.hidden = {32, 32};
  s.trpo.vf_hidden = {32, 32};
  s.mmd.data_subsample = 2;
  const GmmilRunSummary r = run_gmmil("Reacher-v5", demos, "demos.h5", s, dir / "run");
  const nlohmann::json result = nlohmann::json::parse(read_text_file(dir / "run/result.json"));
  const auto& h = result["history"];
  ASSERT_EQ(h.size(), 15u);
  const double first = h[0]["mean_return"].get<double>();
  double last = 0;
  for (int i = 12; i < 15; ++i) last += h[i]["mean_return"].get<double>() / 3;
  std::printf("[ GMMIL Reacher: first iteration %.2f, last three %.2f, eval %.2f, %.1f s ]\n",
              first, last, r.eval_mean_return, r.seconds);
  EXPECT_GT(last, first + 3.0);
  EXPECT_FALSE(result["expert_points"].get<int64_t>() == 0);
  // Its policy file is a Gaussian TRPO policy over the env's Box.
  const auto policy = load_policy_file(dir / "run/policies/gmmil.h5");
  EXPECT_TRUE(policy->action_space().same_kind_and_size(env_spec("Reacher-v5").action_space));
}

#endif  // BATCHIRL_WITH_MUJOCO

}  // namespace
}  // namespace batchirl::il
