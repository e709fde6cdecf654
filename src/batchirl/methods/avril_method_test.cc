#include "batchirl/methods/avril_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/avril.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, fresh_dir, fs, json

IrlConfig avril_config(int64_t steps) {
  IrlConfig c = small_config();
  c.method = kAvrilMethod;
  c.method_tables["avril"]["steps"] = steps;
  c.method_tables["avril"]["eval_every"] = 500;
  return c;
}

TEST(AvrilMethod, WritesAQPolicyTheRunDirectoryReloadsAndRecordsItsTable) {
  const Dataset data = demos(3);
  const fs::path b = fresh_dir("avril");
  const IrlRunSummary s = run_irl(data, "lean-3", avril_config(1500), b);
  EXPECT_TRUE(fs::exists(b / kAvrilFile));
  EXPECT_FALSE(fs::exists(b / "tril.h5"));  // no π0, no TRIL
  const json result = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(result["final_policy"]["path"], kAvrilFile);
  EXPECT_EQ(result["avril"]["steps"], 1500);
  EXPECT_EQ(result["avril"]["history"]["steps"].size(), 4u);  // 0, 500, 1000, 1500
  EXPECT_TRUE(fs::exists(b / kAvrilRewardFile));
  EXPECT_EQ(result["avril"]["reward_file"], kAvrilRewardFile);
  EXPECT_TRUE(result["avril"]["validation_reward_mean"].is_number());
  const IrlConfig back = load_irl_config(b / "config.toml");
  EXPECT_EQ(back.method_tables["avril"]["steps"], 1500);
  EXPECT_EQ(back.method_tables["avril"]["lambda"], 1.0);
  EXPECT_EQ(back.method_tables["avril"]["state_only"], true);
  const auto policy = load_run_policy(b);
  const Split split = split_episodes(data, {IrlConfig{}.train_fraction, 0, 0.0});
  EXPECT_DOUBLE_EQ(top1_accuracy(*policy, split.validation), s.validation_top1.value());
  EXPECT_GT(s.validation_top1.value(), 0.7);
  EXPECT_EQ(il::load_avril(b / kAvrilFile, b / kAvrilRewardFile).history.steps_run, 1500);
  // Resume finds the finished model and does not train again.
  fs::remove(b / "result.json");
  run_irl(data, "lean-3", avril_config(1500), b, /*resume=*/true);
  EXPECT_NE(
      read_text_file(b / "log.txt").find("avril: reusing policies/avril.h5 and avril_reward.h5"),
      std::string::npos);
  EXPECT_EQ(json::parse(read_text_file(b / "result.json"))["avril"], result["avril"]);
  fs::remove_all(b);
}

TEST(AvrilMethod, BadSettingsAreOneLineErrorsNamingTheKey) {
  const fs::path dir = fresh_dir("avril_bad");
  fs::create_directories(dir);
  auto error_of = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "bad.toml", "method = \"avril\"\n" + text);
    try {
      load_irl_config(dir / "bad.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string l = error_of("[avril]\nlambda = -1.0\n");
  EXPECT_NE(l.find("avril.lambda: must be >= 0, got -1"), std::string::npos) << l;
  EXPECT_EQ(l.find('\n'), std::string::npos) << l;
  EXPECT_NE(error_of("[avril]\nlamda = 3\n").find("avril: unknown key 'lamda'"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
