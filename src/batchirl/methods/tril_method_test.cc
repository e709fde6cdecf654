#include "batchirl/methods/tril_method.h"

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

TEST(TrilMethod, SameSeedSameRunAndPiZeroIsTheFinalPolicy) {
  Dataset data = demos(3);
  IrlConfig c = small_config();
  c.method = "tril";
  fs::path a = fresh_dir("a"), b = fresh_dir("b");
  IrlRunSummary ra = run_irl(data, "x", c, a);
  IrlRunSummary rb = run_irl(data, "x", c, b);
  EXPECT_EQ(ra.validation_top1, rb.validation_top1);
  json ja = json::parse(read_text_file(a / "result.json"));
  EXPECT_EQ(ja["final_policy"]["path"], "tril.h5");
  EXPECT_FALSE(fs::exists(a / "history.csv"));
  EXPECT_TRUE(il::load_tril(a / "tril.h5").has_transition_head());
  // Its training record, as bc's: the best iteration and whether that was the untrained network.
  const il::TrilModel m = il::load_tril(a / "tril.h5");
  EXPECT_EQ(ja["tril"]["best_iteration"], m.history.best_iteration);
  EXPECT_EQ(ja["tril"]["returned_untrained"], m.history.best_iteration == 0);
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
}  // namespace batchirl
