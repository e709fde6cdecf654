#include "batchirl/methods/random_method.h"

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

TEST(RandomMethod, RandomBaselineTrainsNothing) {
  Dataset data = demos(3);
  fs::path out = fresh_dir("random");
  IrlRunSummary s = run_irl(data, "lean-3", baseline_config("random"), out);
  EXPECT_FALSE(fs::exists(out / "tril.h5"));
  EXPECT_TRUE(fs::exists(out / "result.json"));
  auto policy = load_run_policy(out);
  EXPECT_EQ(policy->name(), "random");
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1).value(), s.validation_top1.value());
  // Uniform scores on 2 actions: top-1 is 1/2 exactly; top-3 is undefined, null in result.json.
  EXPECT_EQ(s.validation_top1.value(), 0.5);
  EXPECT_FALSE(s.validation_top3.has_value());
  const json result = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(result["validation_top1"], 0.5);
  ASSERT_TRUE(result.contains("validation_top3"));
  EXPECT_TRUE(result["validation_top3"].is_null());
  fs::remove_all(out);
}

}  // namespace
}  // namespace batchirl
