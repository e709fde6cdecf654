#include "batchirl/methods/tril_dsfn_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, baseline_config, fresh_dir, json_vector, fs,
                            // json

TEST(TrilDsfnMethod, TrilDsfnWritesAReloadableRunDirectory) {
  Dataset data = demos(4);
  fs::path out = fresh_dir("full");
  IrlRunSummary s = run_irl(data, "lean-4", small_config(), out);
  EXPECT_EQ(s.method, "tril+dsfn");
  EXPECT_EQ(s.iterations, 2);
  EXPECT_EQ(s.stop_reason, "max_iterations");
  for (const char* f : {"config.toml", "result.json", "history.csv", "reward_weights.json",
                        "tril.h5", "policies/pi_1.h5", "policies/pi_2.h5", "log.txt"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  json result = json::parse(read_text_file(out / "result.json"));
  ASSERT_EQ(result["history"].size(), 3u);
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  EXPECT_EQ(w["w"].size(), static_cast<std::size_t>(64 + 2));  // trunk_onehot φ
  EXPECT_NEAR(
      Eigen::Map<const Eigen::VectorXd>(w["w"].get<std::vector<double>>().data(), 66).norm(), 1.0,
      1e-9);
  // The run directory reloads and re-evaluates to the same numbers.
  auto policy = load_run_policy(out);
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1).value(), s.validation_top1);
  EXPECT_DOUBLE_EQ(result["validation_top1"].get<double>(), s.validation_top1);
  // The config as run parses back to what was run: the given settings plus the seeds the run
  // derived (an independent expectation, not the file compared with itself).
  IrlConfig again = load_irl_config(out / "config.toml");
  IrlConfig expected = small_config();
  expected.tril.quiet = true;
  EXPECT_EQ(to_json_value(again).dump(), to_json_value(expected).dump());
  EXPECT_EQ(again.al.max_iterations, 2);
  EXPECT_EQ(again.dqn.max_iterations, 1000);
  fs::remove_all(out);
}
// The default loop (noise rule, uniform contrast) records what it matched against and why it
// stopped, and makes at least one solve even when π0 already matches the expert.
TEST(TrilDsfnMethod, NoiseRuleRecordsToleranceContrastAndSupport) {
  Dataset data = demos(4);
  fs::path out = fresh_dir("noise");
  IrlConfig c = small_config();
  c.al = BatchAlSettings{};
  c.al.max_iterations = 2;
  ASSERT_EQ(c.al.stop_rule, StopRule::kNoise);
  IrlRunSummary s = run_irl(data, "lean-4", c, out);
  EXPECT_GE(s.iterations, 1);  // min_iterations
  EXPECT_TRUE(s.stop_reason == "matched" || s.stop_reason == "max_iterations") << s.stop_reason;
  json r = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(r["stop_rule"], "noise");
  const double gap_u = r["contrasts"]["uniform"]["gap"].get<double>();
  EXPECT_GT(gap_u, 0.0);
  // τ = max(bootstrap, 0.1 · the uniform policy's gap).
  EXPECT_NEAR(r["tolerance"]["contrast"].get<double>(), 0.1 * gap_u, 1e-12);
  EXPECT_DOUBLE_EQ(r["tolerance"]["value"].get<double>(),
                   std::max(r["tolerance"]["bootstrap"].get<double>(), 0.1 * gap_u));
  EXPECT_GT(r["tolerance"]["bootstrap"].get<double>(), 0.0);  // 4 episodes: a real spread
  const double share = r["support"]["multi_action_share"].get<double>();
  EXPECT_GE(share, 0.0);
  EXPECT_LE(share, 1.0);
  for (const json& row : r["history"]) {
    EXPECT_EQ(row["matched"].get<bool>(),
              row["gap"].get<double>() <= r["tolerance"]["value"].get<double>());
    EXPECT_GE(row["empirical_value_error"].get<double>(), 0.0);
    EXPECT_LE(row["same_action_as_behavior"].get<double>(), 1.0);
  }
  // π0 = TRIL agrees with itself everywhere.
  EXPECT_EQ(r["history"][0]["same_action_as_behavior"].get<double>(), 1.0);
  // The reward was fitted with the contrast in the set.
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  EXPECT_EQ(w["mixture_members"][0], "uniform");
  fs::remove_all(out);
}

// Ablation starts: the loop can start from the uniform policy; the result says so.
TEST(TrilDsfnMethod, UniformStartIsRecorded) {
  Dataset data = demos(4);
  fs::path out = fresh_dir("uniform_start");
  IrlConfig c = small_config();
  c.pi0 = "uniform";
  c.al.max_iterations = 1;
  IrlRunSummary s = run_irl(data, "lean-4", c, out);
  EXPECT_EQ(s.iterations, 1);
  json r = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(r["start"], "uniform");
  EXPECT_EQ(r["history"][0]["policy"], "");
  EXPECT_EQ(r["final_policy"]["path"], "policies/pi_1.h5");
  c.al.final_policy = FinalPolicy::kMixture;
  EXPECT_THROW(validate(c), Error);
  c.pi0 = "cloned";
  c.al.final_policy = FinalPolicy::kBestIrl;
  EXPECT_THROW(validate(c), Error);
  fs::remove_all(out);
}

TEST(TrilDsfnMethod, ResumedRunEqualsUninterruptedOne) {
  Dataset data = collect_episodes(*make_env("CartPole-v0"), test_util::LeanCartPolePolicy(),
                                  RolloutSettings{.episodes = 3, .seed = 7, .stochastic = false});
  IrlConfig c = small_config();
  c.tril.max_iterations = 800;
  c.dsfn.max_iterations = 600;
  c.dqn.max_iterations = 400;
  const fs::path a = fs::temp_directory_path() / "batchirl_resume_a";
  const fs::path b = fs::temp_directory_path() / "batchirl_resume_b";
  fs::remove_all(a);
  fs::remove_all(b);
  run_irl(data, "x", c, a);
  // A run killed during its second IRL iteration: π_2 and its record are missing, no result yet.
  fs::copy(a, b, fs::copy_options::recursive);
  fs::remove(b / "result.json");
  fs::remove(b / "policies" / "pi_2.h5");
  json progress = json::parse(read_text_file(b / "progress.json"));
  progress["dqn_iterations"].erase("2");
  progress["mu"].erase("2");
  write_text_atomically(b / "progress.json", progress.dump());
  run_irl(data, "x", c, b, /*resume=*/true);
  json ra = json::parse(read_text_file(a / "result.json"));
  json rb = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(ra["history"], rb["history"]);
  EXPECT_EQ(ra["validation_top1"], rb["validation_top1"]);
  EXPECT_EQ(ra["final_policy"], rb["final_policy"]);
  EXPECT_NE(read_text_file(b / "log.txt").find("reused from an earlier run"), std::string::npos);
  // A different configuration cannot resume that directory.
  c.dqn.max_iterations = 500;
  EXPECT_THROW(run_irl(data, "x", c, b, true), Error);
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
}  // namespace batchirl
