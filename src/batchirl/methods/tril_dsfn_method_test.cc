#include "batchirl/methods/tril_dsfn_method.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/tril.h"
#include "batchirl/methods/stages.h"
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
  // π0's training, as the tril method records it: the saved model's own history.
  const il::TrilModel pi0 = il::load_tril(out / "tril.h5");
  ASSERT_TRUE(result.contains("tril"));
  EXPECT_EQ(result["tril"]["best_iteration"].get<int64_t>(), pi0.history.best_iteration);
  EXPECT_EQ(result["tril"]["iterations_run"].get<int64_t>(), pi0.history.iterations_run);
  EXPECT_EQ(result["tril"]["returned_untrained"].get<bool>(), pi0.history.best_iteration == 0);
  EXPECT_FALSE(result.contains("bc"));     // the loop starts from TRIL's π0
  EXPECT_FALSE(result.contains("kfold"));  // validation stopping
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  EXPECT_EQ(w["w"].size(), static_cast<std::size_t>(64 + 2));  // trunk_onehot φ
  EXPECT_NEAR(
      Eigen::Map<const Eigen::VectorXd>(w["w"].get<std::vector<double>>().data(), 66).norm(), 1.0,
      1e-9);
  // The run directory reloads and re-evaluates to the same numbers.
  auto policy = load_run_policy(out);
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1).value(), s.validation_top1.value());
  EXPECT_DOUBLE_EQ(result["validation_top1"].get<double>(), s.validation_top1.value());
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

// The uniform contrast imagined in TRIL's transition model: its μ carries the whole discounted
// mass of an episode that never ends (the model knows no termination), where the off-policy
// estimate of the same policy on this expert-only batch does not; only a method with a
// transition model accepts the setting.
TEST(TrilDsfnMethod, ImaginedContrastCarriesTheFullDiscountedMass) {
  Dataset data = demos(4);
  IrlConfig c = small_config();
  c.al = BatchAlSettings{};
  c.al.max_iterations = 1;
  c.al.model_rollouts = 32;
  auto action_mass = [&](const fs::path& out) {
    json r = json::parse(read_text_file(out / "result.json"));
    std::vector<double> mu = r["contrasts"]["uniform"]["mu"].get<std::vector<double>>();
    return mu[mu.size() - 2] + mu[mu.size() - 1];  // the one-hot(a) block, (1 − γ)-scaled
  };
  fs::path dsfn = fresh_dir("contrast_dsfn"), model = fresh_dir("contrast_model");
  run_irl(data, "lean-4", c, dsfn);
  c.al.contrast = Contrast::kUniformModel;
  run_irl(data, "lean-4", c, model);
  EXPECT_NEAR(action_mass(model), 1.0 - std::pow(0.99, 688), 1e-9);
  EXPECT_LT(action_mass(dsfn), action_mass(model) - 0.05);
  EXPECT_NE(read_text_file(model / "log.txt").find("imagined in TRIL's model"), std::string::npos);
  c.method = "lstd-mu";
  c.tril.max_iterations = 300;
  fs::path lstd = fresh_dir("contrast_lstd");
  EXPECT_THROW(run_irl(data, "lean-4", c, lstd), Error);
  fs::remove_all(dsfn);
  fs::remove_all(model);
  fs::remove_all(lstd);
}

// The default contrast (auto) follows how the train split's episodes end: estimated off-policy
// where they are cut by the time limit (these CartPole demos), imagined in TRIL's model where
// they end terminated; lstd-mu, which has no model, keeps the off-policy estimate either way.
TEST(TrilDsfnMethod, AutoContrastFollowsHowTheEpisodesEnd) {
  Dataset data = demos(4);
  ASSERT_EQ(terminated_share(data), 0.0);
  Dataset ended = data;
  for (int e = 0; e < ended.num_episodes(); ++e) {
    ended.terminated[ended.episode_end(e) - 1] = 1;
    ended.truncated[ended.episode_end(e) - 1] = 0;
  }
  EXPECT_EQ(terminated_share(ended), 1.0);
  Dataset half = data;
  half.terminated[half.episode_end(0) - 1] = 1;
  half.truncated[half.episode_end(0) - 1] = 0;
  EXPECT_EQ(terminated_share(half), 0.25);

  IrlConfig c = small_config();
  c.al = BatchAlSettings{};
  ASSERT_EQ(c.al.contrast, Contrast::kAuto);
  c.al.max_iterations = 1;
  c.al.model_rollouts = 32;
  auto estimated_by = [](const fs::path& out) {
    json r = json::parse(read_text_file(out / "result.json"));
    return r["contrasts"]["uniform"]["estimated_by"].get<std::string>();
  };
  fs::path cut = fresh_dir("auto_cut"), term = fresh_dir("auto_term"), lstd = fresh_dir("auto_l");
  run_irl(data, "lean-4", c, cut);
  EXPECT_EQ(estimated_by(cut), "off_policy");
  run_irl(ended, "lean-4-terminated", c, term);
  EXPECT_EQ(estimated_by(term), "model_rollouts");
  EXPECT_NE(read_text_file(term / "log.txt").find("-> uniform_model"), std::string::npos);
  c.method = "lstd-mu";
  c.tril.max_iterations = 300;
  run_irl(ended, "lean-4-terminated", c, lstd);
  EXPECT_EQ(estimated_by(lstd), "off_policy");
  for (const auto& d : {cut, term, lstd}) fs::remove_all(d);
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
  RolloutSettings three;
  three.episodes = 3;
  three.seed = 7;
  Dataset data = collect_episodes(*make_env("CartPole-v0"), test_util::LeanCartPolePolicy(), three);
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
  // A type-wrong progress.json is an input error naming the file and field (not an internal one).
  auto resume_error = [&](const json& p) {
    write_text_atomically(b / "progress.json", p.dump());
    try {
      run_irl(data, "x", c, b, /*resume=*/true);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  json bad = progress;
  bad["mu"]["1"] = "x";
  EXPECT_NE(resume_error(bad).find("progress.json: mu.1: must be a non-empty array"),
            std::string::npos);
  bad = progress;
  bad["mu"]["1"] = {1.0, 2.0};
  EXPECT_NE(resume_error(bad).find("progress.json: mu.1: 2 values"), std::string::npos);
  bad = progress;
  bad["dqn_iterations"]["1"] = -3;
  EXPECT_NE(resume_error(bad).find("dqn_iterations.1: must be an integer"), std::string::npos);
  EXPECT_NE(resume_error(json::array()).find("must be an object"), std::string::npos);
  // A different configuration cannot resume that directory.
  c.dqn.max_iterations = 500;
  EXPECT_THROW(run_irl(data, "x", c, b, true), Error);
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
}  // namespace batchirl
