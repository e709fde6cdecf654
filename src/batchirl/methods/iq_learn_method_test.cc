#include "batchirl/methods/iq_learn_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/iq_learn.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, fresh_dir, fs, json

IrlConfig iq_config(int64_t steps) {
  IrlConfig c = small_config();
  c.method = kIqLearnMethod;
  c.method_tables["iq_learn"]["steps"] = steps;
  c.method_tables["iq_learn"]["eval_every"] = 500;
  return c;
}

TEST(IqLearnMethod, WritesAQPolicyTheRunDirectoryReloadsAndRecordsItsTable) {
  const Dataset data = demos(3);
  const fs::path b = fresh_dir("iq_learn");
  const IrlRunSummary s = run_irl(data, "lean-3", iq_config(1500), b);
  EXPECT_TRUE(fs::exists(b / kIqLearnFile));
  EXPECT_FALSE(fs::exists(b / "tril.h5"));  // no π0, no TRIL
  const json result = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(result["final_policy"]["kind"], "file");
  EXPECT_EQ(result["final_policy"]["path"], kIqLearnFile);
  EXPECT_EQ(result["iq_learn"]["steps"], 1500);
  EXPECT_EQ(result["iq_learn"]["history"]["steps"].size(), 4u);  // 0, 500, 1000, 1500
  // The recovered reward ranks the expert's action first on the validation split.
  EXPECT_GT(result["iq_learn"]["validation_reward_expert_action"].get<double>(),
            result["iq_learn"]["validation_reward_other_actions"].get<double>());
  // config.toml records the whole [iq_learn] table, defaults included.
  const IrlConfig back = load_irl_config(b / "config.toml");
  EXPECT_EQ(back.method_tables["iq_learn"]["steps"], 1500);
  EXPECT_EQ(back.method_tables["iq_learn"]["divergence"], "chi2");
  EXPECT_EQ(back.method_tables["iq_learn"]["value_loss"], "value_expert");
  // load_run_policy gives the greedy Q-policy back, with the recorded validation top-1.
  const auto policy = load_run_policy(b);
  EXPECT_EQ(policy->name(), "dqn");
  const Split split = split_episodes(data, {IrlConfig{}.train_fraction, 0, 0.0});
  EXPECT_DOUBLE_EQ(top1_accuracy(*policy, split.validation), s.validation_top1.value());
  EXPECT_DOUBLE_EQ(result["validation_top1"].get<double>(), s.validation_top1.value());
  EXPECT_GT(s.validation_top1.value(), 0.7);
  // The model file is IQ-Learn's too: its rewards are r = Q − γ·V(s′).
  const il::IqLearnModel m = il::load_iq_learn(b / kIqLearnFile);
  EXPECT_EQ(m.history.steps_run, 1500);
  fs::remove_all(b);
}

TEST(IqLearnMethod, SameSeedGivesTheSameResultAndResumeReusesTheModel) {
  const Dataset data = demos(2);
  const fs::path a = fresh_dir("iq_learn_a"), b = fresh_dir("iq_learn_b");
  IrlConfig c = iq_config(600);
  c.seed = 5;
  run_irl(data, "lean-2", c, a);
  run_irl(data, "lean-2", c, b);
  json ra = json::parse(read_text_file(a / "result.json"));
  json rb = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(ra["iq_learn"], rb["iq_learn"]);
  EXPECT_EQ(ra["validation_top1"], rb["validation_top1"]);
  EXPECT_EQ(read_text_file(a / kIqLearnFile), read_text_file(b / kIqLearnFile));
  // Another seed: another network.
  c.seed = 6;
  run_irl(data, "lean-2", c, b);
  EXPECT_NE(read_text_file(a / kIqLearnFile), read_text_file(b / kIqLearnFile));
  // Resume finds the finished model and does not train again.
  c.seed = 5;
  fs::remove(a / "result.json");
  run_irl(data, "lean-2", c, a, /*resume=*/true);
  EXPECT_NE(read_text_file(a / "log.txt").find("iq-learn: reusing policies/iq_learn.h5"),
            std::string::npos);
  EXPECT_EQ(json::parse(read_text_file(a / "result.json"))["iq_learn"], ra["iq_learn"]);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(IqLearnMethod, BadSettingsAreOneLineErrorsNamingTheKey) {
  const fs::path dir = fresh_dir("iq_learn_bad");
  fs::create_directories(dir);
  auto error_of = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "bad.toml", "method = \"iq-learn\"\n" + text);
    try {
      load_irl_config(dir / "bad.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string t = error_of("[iq_learn]\ntemperature = 0.0\n");
  EXPECT_NE(t.find("iq_learn.temperature: must be > 0, got 0"), std::string::npos) << t;
  EXPECT_EQ(t.find('\n'), std::string::npos) << t;
  const std::string c = error_of("[iq_learn]\nchi2_alpha = -0.5\n");
  EXPECT_NE(c.find("iq_learn.chi2_alpha: must be > 0"), std::string::npos) << c;
  const std::string d = error_of("[iq_learn]\ndivergence = \"kl\"\n");
  EXPECT_NE(d.find("iq_learn.divergence: unknown value 'kl' (expected chi2 or tv)"),
            std::string::npos)
      << d;
  EXPECT_NE(error_of("[iq_learn]\nstepz = 3\n").find("iq_learn: unknown key 'stepz'"),
            std::string::npos);
  fs::remove_all(dir);
}

// `batchirl irl --method iq-learn` then `batchirl eval --run` through the real binary.
TEST(IqLearnMethod, CliIrlThenEvalRun) {
  const fs::path dir = fresh_dir("iq_learn_cli");
  fs::create_directories(dir);
  save_dataset(dir / "demos.h5", demos(3));
  write_text_atomically(dir / "tiny.toml",
                        "quiet = true\n[iq_learn]\nsteps = 2000\neval_every = 1000\n");
  CliRun r = run_cli("irl --data " + (dir / "demos.h5").string() +
                         " --method iq-learn --seed 1 --config " + (dir / "tiny.toml").string() +
                         " --out " + (dir / "run").string(),
                     dir);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "run" / kIqLearnFile));
  r = run_cli("eval --env CartPole-v0 --episodes 3 --run " + (dir / "run").string(), dir);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("CartPole-v0: 3 episodes from seed 0: return"), std::string::npos)
      << r.output;
  // A bad value is one line with exit code 2, before any run directory is written.
  write_text_atomically(dir / "bad.toml", "[iq_learn]\ntemperature = -1.0\n");
  r = run_cli("irl --data " + (dir / "demos.h5").string() + " --method iq-learn --config " +
                  (dir / "bad.toml").string() + " --out " + (dir / "bad").string(),
              dir);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("iq_learn.temperature: must be > 0"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "bad" / "result.json"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
