#include "batchirl/methods/rcal_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/rcal.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, fresh_dir, fs, json

IrlConfig rcal_config(int64_t steps) {
  IrlConfig c = small_config();
  c.method = kRcalMethod;
  c.method_tables["rcal"]["steps"] = steps;
  c.method_tables["rcal"]["eval_every"] = 500;
  return c;
}

TEST(RcalMethod, WritesAQPolicyTheRunDirectoryReloadsAndRecordsItsTable) {
  const Dataset data = demos(3);
  const fs::path b = fresh_dir("rcal");
  const IrlRunSummary s = run_irl(data, "lean-3", rcal_config(1500), b);
  EXPECT_TRUE(fs::exists(b / kRcalFile));
  EXPECT_FALSE(fs::exists(b / "tril.h5"));  // no π0, no TRIL
  const json result = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(result["final_policy"]["path"], kRcalFile);
  EXPECT_EQ(result["rcal"]["steps"], 1500);
  EXPECT_EQ(result["rcal"]["history"]["steps"].size(), 4u);  // 0, 500, 1000, 1500
  // The large margin puts the expert's action first in R = Q − γ·max Q(s′) on held-out states.
  EXPECT_GT(result["rcal"]["validation_reward_expert_action"].get<double>(),
            result["rcal"]["validation_reward_other_actions"].get<double>());
  const IrlConfig back = load_irl_config(b / "config.toml");
  EXPECT_EQ(back.method_tables["rcal"]["steps"], 1500);
  EXPECT_EQ(back.method_tables["rcal"]["lambda"], 0.1);
  EXPECT_EQ(back.method_tables["rcal"]["margin"], 1.0);
  const auto policy = load_run_policy(b);
  const Split split = split_episodes(data, {IrlConfig{}.train_fraction, 0, 0.0});
  EXPECT_DOUBLE_EQ(top1_accuracy(*policy, split.validation), s.validation_top1.value());
  EXPECT_GT(s.validation_top1.value(), 0.7);
  EXPECT_EQ(il::load_rcal(b / kRcalFile).history.steps_run, 1500);
  // Resume finds the finished model and does not train again.
  fs::remove(b / "result.json");
  run_irl(data, "lean-3", rcal_config(1500), b, /*resume=*/true);
  EXPECT_NE(read_text_file(b / "log.txt").find("rcal: reusing policies/rcal.h5"),
            std::string::npos);
  EXPECT_EQ(json::parse(read_text_file(b / "result.json"))["rcal"], result["rcal"]);
  fs::remove_all(b);
}

TEST(RcalMethod, BadSettingsAreOneLineErrorsNamingTheKey) {
  const fs::path dir = fresh_dir("rcal_bad");
  fs::create_directories(dir);
  auto error_of = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "bad.toml", "method = \"rcal\"\n" + text);
    try {
      load_irl_config(dir / "bad.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string l = error_of("[rcal]\nlambda = -1.0\n");
  EXPECT_NE(l.find("rcal.lambda: must be >= 0, got -1"), std::string::npos) << l;
  EXPECT_EQ(l.find('\n'), std::string::npos) << l;
  EXPECT_NE(error_of("[rcal]\nmargn = 3\n").find("rcal: unknown key 'margn'"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
