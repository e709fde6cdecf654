#include "batchirl/methods/valuedice_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/valuedice.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, fresh_dir, fs, json

IrlConfig valuedice_config(int64_t steps) {
  IrlConfig c = small_config();
  c.method = kValueDiceMethod;
  c.method_tables["valuedice"]["steps"] = steps;
  c.method_tables["valuedice"]["eval_every"] = 500;
  return c;
}

TEST(ValueDiceMethod, WritesAPolicyAndNuTheRunDirectoryReloadsAndRecordsItsTable) {
  const Dataset data = demos(3);
  const fs::path b = fresh_dir("valuedice");
  const IrlRunSummary s = run_irl(data, "lean-3", valuedice_config(1000), b);
  EXPECT_TRUE(fs::exists(b / kValueDiceFile));
  EXPECT_TRUE(fs::exists(b / kValueDiceNuFile));
  EXPECT_FALSE(fs::exists(b / "tril.h5"));  // no π0, no TRIL
  const json result = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(result["final_policy"]["path"], kValueDiceFile);
  EXPECT_EQ(result["valuedice"]["steps"], 1000);
  EXPECT_EQ(result["valuedice"]["nu_file"], kValueDiceNuFile);
  EXPECT_EQ(result["valuedice"]["history"]["steps"].size(), 3u);  // 0, 500, 1000
  EXPECT_TRUE(result["valuedice"]["validation_objective"].is_number());
  const IrlConfig back = load_irl_config(b / "config.toml");
  EXPECT_EQ(back.method_tables["valuedice"]["steps"], 1000);
  EXPECT_EQ(back.method_tables["valuedice"]["nu_gradient_penalty"], 10.0);
  EXPECT_EQ(back.method_tables["valuedice"]["alpha"], 0.1);
  const auto policy = load_run_policy(b);
  const Split split = split_episodes(data, {IrlConfig{}.train_fraction, 0, 0.0});
  EXPECT_DOUBLE_EQ(top1_accuracy(*policy, split.validation), s.validation_top1.value());
  EXPECT_EQ(il::load_valuedice(b / kValueDiceFile, b / kValueDiceNuFile).history.steps_run, 1000);
  // Resume finds the finished model and does not train again.
  fs::remove(b / "result.json");
  run_irl(data, "lean-3", valuedice_config(1000), b, /*resume=*/true);
  EXPECT_NE(read_text_file(b / "log.txt")
                .find("valuedice: reusing policies/valuedice.h5 and valuedice_nu.h5"),
            std::string::npos);
  EXPECT_EQ(json::parse(read_text_file(b / "result.json"))["valuedice"], result["valuedice"]);
  fs::remove_all(b);
}

TEST(ValueDiceMethod, BadSettingsAreOneLineErrorsNamingTheKey) {
  const fs::path dir = fresh_dir("valuedice_bad");
  fs::create_directories(dir);
  auto error_of = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "bad.toml", "method = \"valuedice\"\n" + text);
    try {
      load_irl_config(dir / "bad.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string l = error_of("[valuedice]\nnu_gradient_penalty = -1.0\n");
  EXPECT_NE(l.find("valuedice.nu_gradient_penalty: must be >= 0, got -1"), std::string::npos) << l;
  EXPECT_EQ(l.find('\n'), std::string::npos) << l;
  EXPECT_NE(error_of("[valuedice]\nalpah = 3\n").find("valuedice: unknown key 'alpah'"),
            std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
