#include "batchirl/methods/bc_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/methods/test_util.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, baseline_config, fresh_dir, json_vector, fs, json

TEST(BcMethod, IsTrilWithoutTransitionHeadAndRecordsLambdaZero) {
  Dataset data = demos(3);
  IrlConfig c = small_config();
  c.method = "bc";
  fs::path b = fresh_dir("bc");
  run_irl(data, "x", c, b);
  il::TrilModel bc = il::load_tril(b / "tril.h5");
  EXPECT_FALSE(bc.has_transition_head());
  EXPECT_EQ(load_irl_config(b / "config.toml").tril.lambda, 0.0);
  json result = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(result["final_policy"]["path"], "tril.h5");
  EXPECT_EQ(result["stop_reason"], "n/a");
  fs::remove_all(b);
}

}  // namespace
}  // namespace batchirl
