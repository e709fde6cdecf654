#include "batchirl/methods/scirl_method.h"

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

TEST(ScirlMethod, ScirlRecordsClassifierAndMdpSolverPolicies) {
  Dataset data = demos(4);
  fs::path out = fresh_dir("scirl");
  IrlRunSummary s = run_irl(data, "lean-4", baseline_config("scirl"), out);
  EXPECT_EQ(s.method, "scirl");
  for (const char* f : {"config.toml", "result.json", "reward_weights.json", "tril.h5",
                        "policies/scirl_classifier.json", "policies/scirl_dqn.h5", "log.txt"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  json result = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(result["final_policy"]["path"], "policies/scirl_classifier.json");
  const json& pols = result["policies"];
  EXPECT_DOUBLE_EQ(pols["classifier"]["validation_top1"].get<double>(), s.validation_top1.value());
  EXPECT_GT(pols["mdp_solver"]["dqn_iterations"].get<int64_t>(), 0);
  EXPECT_LT(result["scirl"]["objective"].get<double>(),
            result["scirl"]["objective_at_zero"].get<double>());
  // Both policies reload and give the recorded numbers.
  Split split = split_episodes(data, {0.7, 0});
  auto classifier = load_run_policy(out);
  EXPECT_EQ(classifier->name(), "scirl");
  EXPECT_DOUBLE_EQ(top_k_match(*classifier, split.validation, 1).value(),
                   s.validation_top1.value());
  auto dqn = load_policy_file(out / "policies/scirl_dqn.h5");
  EXPECT_DOUBLE_EQ(top_k_match(*dqn, split.validation, 1).value(),
                   pols["mdp_solver"]["validation_top1"].get<double>());
  // The reward handed to the DQN is the classifier's w, unit-normed.
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  const Eigen::VectorXd wc = json_vector(w["w_classifier"]);
  EXPECT_LT((json_vector(w["w"]) - wc / wc.norm()).cwiseAbs().maxCoeff(), 1e-12);
  // A corrupted basis record is caught on load rather than silently giving another policy.
  json file = json::parse(read_text_file(out / "policies/scirl_classifier.json"));
  file["features"]["basis"]["offsets"][0] = 0.123;
  write_text_atomically(out / "policies/bad.json", file.dump());
  EXPECT_THROW(load_policy_file(out / "policies/bad.json"), Error);
  fs::remove_all(out);
}

}  // namespace
}  // namespace batchirl
