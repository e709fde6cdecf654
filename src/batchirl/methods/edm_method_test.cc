#include "batchirl/methods/edm_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/edm.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, fresh_dir, fs, json

IrlConfig edm_config(int64_t steps) {
  IrlConfig c = small_config();
  c.method = kEdmMethod;
  c.method_tables["edm"]["steps"] = steps;
  c.method_tables["edm"]["eval_every"] = 500;
  return c;
}

TEST(EdmMethod, WritesAPolicyTheRunDirectoryReloadsAndRecordsItsTable) {
  const Dataset data = demos(3);
  const fs::path b = fresh_dir("edm");
  const IrlRunSummary s = run_irl(data, "lean-3", edm_config(1000), b);
  EXPECT_TRUE(fs::exists(b / kEdmFile));
  EXPECT_FALSE(fs::exists(b / "tril.h5"));  // no π0, no TRIL
  const json result = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(result["final_policy"]["path"], kEdmFile);
  EXPECT_EQ(result["edm"]["steps"], 1000);
  EXPECT_EQ(result["edm"]["history"]["steps"].size(), 3u);  // 0, 500, 1000
  EXPECT_TRUE(result["edm"]["validation_cross_entropy"].is_number());
  const IrlConfig back = load_irl_config(b / "config.toml");
  EXPECT_EQ(back.method_tables["edm"]["steps"], 1000);
  EXPECT_EQ(back.method_tables["edm"]["sgld_steps"], 20);
  EXPECT_EQ(back.method_tables["edm"]["occupancy_weight"], 1.0);
  const auto policy = load_run_policy(b);
  const Split split = split_episodes(data, {IrlConfig{}.train_fraction, 0, 0.0});
  EXPECT_DOUBLE_EQ(top1_accuracy(*policy, split.validation), s.validation_top1.value());
  EXPECT_GT(s.validation_top1.value(), 0.7);
  EXPECT_EQ(il::load_edm(b / kEdmFile).history.steps_run, 1000);
  // Resume finds the finished model and does not train again.
  fs::remove(b / "result.json");
  run_irl(data, "lean-3", edm_config(1000), b, /*resume=*/true);
  EXPECT_NE(read_text_file(b / "log.txt").find("edm: reusing policies/edm.h5 (1000 steps)"),
            std::string::npos);
  EXPECT_EQ(json::parse(read_text_file(b / "result.json"))["edm"], result["edm"]);
  fs::remove_all(b);
}

// EDM's protocol keeps (s, a) only: without s' it learns the very same model.
TEST(EdmMethod, SaOnlyDataGivesTheSameModel) {
  const Dataset data = demos(3);
  const fs::path a = fresh_dir("edm_full"), b = fresh_dir("edm_sa");
  run_irl(data, "lean-3", edm_config(500), a);
  run_irl(without_next_observations(data), "lean-3-sa", edm_config(500), b);
  EXPECT_EQ(read_text_file(a / kEdmFile), read_text_file(b / kEdmFile));
  EXPECT_EQ(json::parse(read_text_file(a / "result.json"))["edm"],
            json::parse(read_text_file(b / "result.json"))["edm"]);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(EdmMethod, BadSettingsAreOneLineErrorsNamingTheKey) {
  const fs::path dir = fresh_dir("edm_bad");
  fs::create_directories(dir);
  auto error_of = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "bad.toml", "method = \"edm\"\n" + text);
    try {
      load_irl_config(dir / "bad.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string l = error_of("[edm]\nsgld_noise = -1.0\n");
  EXPECT_NE(l.find("edm.sgld_noise: must be >= 0, got -1"), std::string::npos) << l;
  EXPECT_EQ(l.find('\n'), std::string::npos) << l;
  EXPECT_NE(error_of("[edm]\nsgld_stpes = 3\n").find("edm: unknown key 'sgld_stpes'"),
            std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
