#include "batchirl/il/gmmil.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/test_util.h"
#include "batchirl/eval/collect.h"
#include "batchirl/il/hypercube.h"
#include "batchirl/rl/trpo_policy.h"

namespace batchirl::il {
namespace {

using nlohmann::json;

TEST(Hypercube, ExpertDemosRecordTheEnvsObservationsAndReachTheGoal) {
  const Dataset d = hypercube_expert_demos("HypercubeNav-d5-Nuisance-v0", 5, 0);
  EXPECT_EQ(d.num_episodes(), 5);
  EXPECT_EQ(d.obs_dim(), 10);
  EXPECT_EQ(d.num_actions, 4);
  for (int e = 0; e < 5; ++e) {
    EXPECT_TRUE(d.terminated[d.episode_end(e) - 1]) << e;
    EXPECT_EQ(d.episode_return(e), -static_cast<double>(d.episode_length(e)));
    EXPECT_EQ(d.observations(d.episode_begin(e), 0), 0.0f);  // starts at the origin
  }
  const TimeToGoal t = hypercube_expert_time_to_goal("HypercubeNav-d5-v0", 50, 0);
  EXPECT_EQ(t.reached_fraction, 1.0);
  EXPECT_GT(t.mean_steps, 20);
  EXPECT_LT(t.mean_steps, 25);
  EXPECT_THROW(hypercube_expert_demos("CartPole-v1", 1, 0), Error);
}

// The expert as a Policy on the state, recorded by the ordinary collector, gives the same
// episodes as hypercube_expert_demos, also where the observation is noisy (it never sees it).
TEST(Hypercube, ExpertPolicyOnTheStateRecordsTheSameDemos) {
  for (const char* id : {"HypercubeNav-d50-Noise1-v0", "HypercubeNav-d5-Nuisance-v0"}) {
    const Dataset want = hypercube_expert_demos(id, 4, 20);
    auto env = make_env(id);
    RolloutSettings rs;
    rs.episodes = 4;
    rs.seed = 20;
    const Dataset got =
        collect_episodes(*env, *hypercube_expert_policy(id), rs, PolicyInput::kState);
    EXPECT_EQ(got.actions, want.actions) << id;
    EXPECT_EQ(got.observations, want.observations) << id;
    EXPECT_EQ(got.episode_starts, want.episode_starts) << id;
  }
  EXPECT_THROW(hypercube_expert_policy("CartPole-v1"), Error);
}

GmmilSettings small_settings() {
  GmmilSettings s;
  s.iterations = 60;
  s.quiet = true;
  s.trpo.batch_steps = 2000;
  s.eval_episodes = 100;
  return s;
}

// GMMIL from 50 demonstrations of the hand-crafted expert on the d = 5 cube learns to reach the
// goal: its time to goal, normalised by the expert's, is close to the thesis's 1.11 (a random
// policy, which rarely reaches the corner within 100 steps, scores about 4.4). The run
// directory holds what the header promises, and its policy file loads back as the same policy.
TEST(Gmmil, LearnsToReachTheGoalOnTheFiveDimensionalCube) {
  batchirl::testing::TempDir dir;
  const Dataset demos = hypercube_expert_demos("HypercubeNav-d5-v0", 50, 7);
  const auto t0 = std::chrono::steady_clock::now();
  const GmmilRunSummary s =
      run_gmmil("HypercubeNav-d5-v0", demos, "demos.h5", small_settings(), dir / "run");
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ GMMIL d5: normalised time to goal %.3f, reached %.2f, final MMD² %.4g, %.1f s ]\n",
              s.normalized_time_to_goal, s.reached_fraction, s.final_mmd2, secs);
  EXPECT_LT(s.normalized_time_to_goal, 1.2);  // seeds 0-3 gave 0.999-1.009; 1 iteration 4.0
  EXPECT_GE(s.reached_fraction, 0.95);
  EXPECT_LT(secs, 60);

  const json result = json::parse(read_text_file(dir / "run/result.json"));
  ASSERT_EQ(result["history"].size(), 60u);
  // The MMD² falls as the policy comes to match the expert.
  EXPECT_LT(result["history"][59]["mmd2"].get<double>(),
            0.5 * result["history"][0]["mmd2"].get<double>());
  EXPECT_EQ(result["final_policy"]["path"], "policies/gmmil.h5");
  EXPECT_NEAR(result["evaluation"]["normalized_time_to_goal"].get<double>(),
              s.normalized_time_to_goal, 1e-12);
  // config.toml records every setting as run and reads back as the same settings.
  const GmmilSettings back = load_gmmil_config(dir / "run/config.toml");
  EXPECT_EQ(back.trpo.iterations, 60);
  EXPECT_EQ(back.trpo.batch_steps, 2000);
  EXPECT_TRUE(back.mmd.favor_zero_expert_reward);  // auto: the cube ends on success
  EXPECT_EQ(read_text_file(dir / "run/log.txt").find("iteration   59:") != std::string::npos, true);
  // The saved policy reaches the goal as the run measured.
  const auto policy = rl::load_trpo_policy(dir / "run/policies/gmmil.h5");
  const TimeToGoal again =
      policy_time_to_goal("HypercubeNav-d5-v0", *policy, 100, 1'000'000'000ULL, true);
  const TimeToGoal expert =
      hypercube_expert_time_to_goal("HypercubeNav-d5-v0", 100, 1'000'000'000ULL);
  EXPECT_NEAR(again.mean_steps / expert.mean_steps, s.normalized_time_to_goal, 1e-12);
}

// A run stopped after 2 iterations and resumed to 5 ends exactly where an uninterrupted 5-iteration
// run does: the same history (MMD², σ_π refreshed at call 3, i.e. after the resume; returns) and
// the same policy parameters. A checkpoint of other settings is refused.
TEST(Gmmil, ResumeFromACheckpointContinuesBitIdentically) {
  batchirl::testing::TempDir dir;
  const Dataset demos = hypercube_expert_demos("HypercubeNav-d5-v0", 10, 1);
  GmmilSettings s;
  s.quiet = true;
  s.eval_episodes = 5;
  s.checkpoint_every = 1;
  s.trpo.batch_steps = 300;
  s.trpo.hidden = {16};
  s.trpo.vf_hidden = {16};
  s.mmd.bandwidth_refresh = 3;
  s.iterations = 5;
  run_gmmil("HypercubeNav-d5-v0", demos, "d", s, dir / "straight");
  s.iterations = 2;
  run_gmmil("HypercubeNav-d5-v0", demos, "d", s, dir / "resumed");
  s.iterations = 5;
  run_gmmil("HypercubeNav-d5-v0", demos, "d", s, dir / "resumed", /*resume=*/true);
  const json a = json::parse(read_text_file(dir / "straight/result.json"));
  const json b = json::parse(read_text_file(dir / "resumed/result.json"));
  ASSERT_EQ(b["history"].size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(a["history"][i]["mmd2"], b["history"][i]["mmd2"]) << i;
    EXPECT_EQ(a["history"][i]["sigma_pi"], b["history"][i]["sigma_pi"]) << i;
    EXPECT_EQ(a["history"][i]["mean_return"], b["history"][i]["mean_return"]) << i;
  }
  EXPECT_NE(a["history"][2]["sigma_pi"], a["history"][3]["sigma_pi"]);  // refreshed at call 3
  rl::TrpoPolicyModel pa(ActionSpace::discrete(4), 5, {16}, 0.0, 0), pb = pa;
  std::optional<nn::Normalizer> na, nb;
  rl::load_trpo_model(dir / "straight/policies/gmmil.h5", pa, na);
  rl::load_trpo_model(dir / "resumed/policies/gmmil.h5", pb, nb);
  EXPECT_EQ(pa.params(), pb.params());
  ASSERT_TRUE(na && nb);
  EXPECT_EQ(na->mean, nb->mean);
  EXPECT_NE(read_text_file(dir / "resumed/log.txt").find("resume: continuing after iteration 1"),
            std::string::npos);
  s.seed = 9;
  try {
    run_gmmil("HypercubeNav-d5-v0", demos, "d", s, dir / "resumed", true);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("different settings"), std::string::npos) << e.what();
  }
}

TEST(Gmmil, BadInputIsAOneLineErrorBeforeAnythingIsWritten) {
  batchirl::testing::TempDir dir;
  const Dataset demos = hypercube_expert_demos("HypercubeNav-d5-v0", 3, 0);
  auto message = [&](const std::string& env, const Dataset& d) {
    try {
      run_gmmil(env, d, "demos.h5", small_settings(), dir / "run");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("Nope-v0", demos).find("unknown environment id 'Nope-v0'"), std::string::npos);
  EXPECT_EQ(message("HypercubeNav-d50-v0", demos),
            "demos.h5: observations have 5 dimensions, HypercubeNav-d50-v0 has 50");
  EXPECT_EQ(message("CartPole-v1", hypercube_expert_demos("HypercubeNav-d5-Nuisance-v0", 1, 0))
                .find("observations have 10 dimensions"),
            10u);
  Dataset three = demos;  // the widths fit, the action space does not
  three.num_actions = 3;
  EXPECT_EQ(message("HypercubeNav-d5-v0", three),
            "demos.h5: actions Discrete(3) do not fit HypercubeNav-d5-v0's Discrete(4)");
  EXPECT_FALSE(std::filesystem::exists(dir / "run"));
  GmmilSettings bad = small_settings();
  bad.mmd.data_subsample = 0;
  try {
    run_gmmil("HypercubeNav-d5-v0", demos, "demos.h5", bad, dir / "run");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("data_subsample: must be >= 1"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "run"));
}

}  // namespace
}  // namespace batchirl::il
