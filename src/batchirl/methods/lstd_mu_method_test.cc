#include "batchirl/methods/lstd_mu_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, baseline_config, fresh_dir, json_vector, fs,
                            // json

TEST(LstdMuMethod, LstdMuRunsTheLoopOnTheHandMadeBasisWithoutAnEnvironment) {
  Dataset data = demos(4);
  ASSERT_EQ(data.env_id, "CartPole-v0");
  fs::path out = fresh_dir("lstd");
  const int64_t envs = Env::instances_created();
  IrlRunSummary s = run_irl(data, "lean-4", baseline_config("lstd-mu"), out);
  EXPECT_EQ(Env::instances_created(), envs);  // batch only: the basis needs only the env's box
  EXPECT_EQ(s.method, "lstd-mu");
  EXPECT_EQ(s.iterations, 2);
  for (const char* f : {"config.toml", "result.json", "history.csv", "reward_weights.json",
                        "tril.h5", "policies/pi_1.h5", "policies/pi_2.h5", "log.txt"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  // π0 is behaviour cloning by default (baseline.pi0 = "bc").
  EXPECT_FALSE(il::load_tril(out / "tril.h5").has_transition_head());
  json result = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(result["features"], "basis:fourier");
  ASSERT_EQ(result["lstd_fits"].size(), 3u);  // π0, π1, π2
  EXPECT_EQ(result["lstd_fits"][0]["dim_psi"], 200);
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  EXPECT_EQ(w["w"].size(), 200u);  // 100 random Fourier features x 2 actions
  EXPECT_NEAR(json_vector(w["w"]).norm(), 1.0, 1e-9);
  // (1−γ)μ_E and every (1−γ)μ_j are recorded; the margin is the distance of μ_E to their hull.
  EXPECT_EQ(result["mu_expert"].size(), 200u);
  auto policy = load_run_policy(out);
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1).value(), s.validation_top1.value());
  IrlConfig again = load_irl_config(out / "config.toml");
  EXPECT_EQ(again.method, "lstd-mu");
  EXPECT_EQ(again.baseline.features, "basis");
  EXPECT_DOUBLE_EQ(again.baseline.lstd.ridge, 0.01);
  fs::remove_all(out);
}

}  // namespace
}  // namespace batchirl
