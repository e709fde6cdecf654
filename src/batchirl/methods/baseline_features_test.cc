#include "batchirl/methods/baseline_features.h"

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

TEST(BaselineFeatures, BaselinesWarmStartedWithTrilFeatures) {
  Dataset data = demos(3);
  fs::path out = fresh_dir("scirl_tril");
  IrlConfig c = baseline_config("scirl");
  c.baseline.features = "tril";  // π0 stays BC, so TRIL is trained beside it for φ
  IrlRunSummary s = run_irl(data, "lean-3", c, out);
  EXPECT_TRUE(fs::exists(out / "tril_features.h5"));
  EXPECT_TRUE(il::load_tril(out / "tril_features.h5").has_transition_head());
  json result = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(result["features"], "tril:trunk_onehot");
  auto policy = load_run_policy(out);
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1).value(), s.validation_top1.value());
  // A dataset whose env has no hand-made basis works with TRIL's φ, and fails with the basis.
  data.env_id = "Sepsis";
  c.method = "lstd-mu";
  c.al.max_iterations = 1;
  c.baseline.pi0 = "tril";  // one model for π0 and φ
  EXPECT_NO_THROW(run_irl(data, "sepsis-like", c, out / "lstd"));
  EXPECT_FALSE(fs::exists(out / "lstd" / "tril_features.h5"));
  c.baseline.features = "basis";
  try {
    run_irl(data, "sepsis-like", c, out / "unknown");
    ADD_FAILURE() << "no error for an env without a basis";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Sepsis"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out / "unknown" / "tril.h5"));  // failed before any training
  fs::remove_all(out);
}

}  // namespace
}  // namespace batchirl
