#include "batchirl/methods/bc_method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/split.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/continuous_bc.h"
#include "batchirl/il/test_util.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, baseline_config, fresh_dir, json_vector, fs,
                            // json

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
  // How training ended, with the fallback named: best_iteration 0 is the untrained network.
  EXPECT_EQ(result["bc"]["best_iteration"], bc.history.best_iteration);
  EXPECT_EQ(result["bc"]["iterations_run"], bc.history.iterations_run);
  EXPECT_EQ(result["bc"]["returned_untrained"], bc.history.best_iteration == 0);
  fs::remove_all(b);
}

TEST(BcMethod, RegressesBoxActionsAndReportsTheirSquaredError) {
  const Dataset data = il::fixtures::smooth_box(10, 100, 4, 0.05, 3);
  IrlConfig c = small_config();
  c.method = "bc";
  c.tril.hidden = {32, 32};
  c.tril.feature_dim = 16;
  c.tril.adam.lr = 1e-3;
  c.tril.max_iterations = 2000;
  c.tril.eval_every = 250;
  c.test_fraction = 0.2;
  fs::path b = fresh_dir("bc_box");
  const IrlRunSummary s = run_irl(data, "x", c, b);
  json result = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(result["final_policy"]["path"], "bc.h5");
  auto policy = load_run_policy(b);
  EXPECT_EQ(policy->name(), "gaussian");
  // Box actions have no top-k: null, and the squared error instead, on validation and on the
  // test episodes the method never saw.
  EXPECT_TRUE(result["validation_top1"].is_null());
  EXPECT_TRUE(result["test_top1"].is_null());
  EXPECT_FALSE(s.validation_top1.has_value());
  const auto val_ids = result["validation_episodes"].get<std::vector<int>>();
  const auto test_ids = result["test_episodes"].get<std::vector<int>>();
  ASSERT_EQ(test_ids.size(), 2u);
  EXPECT_DOUBLE_EQ(result["validation_action_mse"].get<double>(),
                   greedy_action_mse(*policy, data.subset(val_ids)));
  const double test_mse = result["test_action_mse"].get<double>();
  EXPECT_DOUBLE_EQ(test_mse, greedy_action_mse(*policy, data.subset(test_ids)));
  EXPECT_LT(test_mse, 0.03);  // well under the actions' second moment (≈ 0.33)
  EXPECT_EQ(s.test_action_mse.value(), test_mse);
  EXPECT_EQ(load_irl_config(b / "config.toml").tril.lambda, 0.0);

  const il::ContinuousBcModel saved = il::load_continuous_bc(b / "bc.h5");
  EXPECT_EQ(result["bc"]["best_iteration"], saved.history.best_iteration);
  EXPECT_GT(saved.history.best_iteration, 0);
  EXPECT_EQ(result["bc"]["returned_untrained"], false);
  EXPECT_EQ(result["bc"]["best_val_mse"], saved.history.best_val_mse);

  // --resume reuses bc.h5: the same policy and record, no retraining.
  const auto before = read_text_file(b / "bc.h5");
  run_irl(data, "x", c, b, /*resume=*/true);
  EXPECT_EQ(read_text_file(b / "bc.h5"), before);
  const json resumed = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(resumed["test_action_mse"].get<double>(), test_mse);
  EXPECT_EQ(resumed["bc"], result["bc"]);
  fs::remove_all(b);
}

TEST(BcMethod, DiscreteOnlyMethodsStillRejectBoxData) {
  const Dataset data = il::fixtures::smooth_box(3, 20, 4, 0.05, 3);
  for (const std::string m : {"tril", "tril+dsfn", "random"}) {
    IrlConfig c = small_config();
    c.method = m;
    try {
      run_irl(data, "box.h5", c, fresh_dir("bc_box_reject"));
      ADD_FAILURE() << m << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("needs discrete actions"), std::string::npos)
          << e.what();
    }
  }
}

// [tril] stopping = "fixed": π0 trains on every non-test episode for max_iterations steps, on
// both action kinds; the default keeps 30 % of them for early stopping.
TEST(BcMethod, FixedStoppingTrainsOnEveryEpisodeForEveryStep) {
  IrlConfig c = small_config();
  c.method = "bc";
  c.tril.max_iterations = 600;
  c.tril.eval_every = 200;
  c.test_fraction = 0.25;
  c.tril.stopping = il::TrilStopping::kFixed;
  const Dataset discrete = demos(4), box = il::fixtures::smooth_box(4, 50, 4, 0.05, 3);
  for (const Dataset* data : {&discrete, &box}) {
    fs::path b = fresh_dir("bc_fixed");
    run_irl(*data, "x", c, b);
    const json result = json::parse(read_text_file(b / "result.json"));
    const auto test_ids = result["test_episodes"].get<std::vector<int>>();
    ASSERT_EQ(test_ids.size(), 1u);
    const int64_t seen = data->num_transitions() - data->subset(test_ids).num_transitions();
    EXPECT_EQ(result["bc"]["iterations_run"], 600);
    EXPECT_EQ(result["bc"]["best_iteration"], 600);
    if (data == &discrete) {
      const il::TrilModel m = il::load_tril(b / "tril.h5");
      EXPECT_EQ(m.history.train_transitions, seen);
      EXPECT_TRUE(m.history.overlapping_split);
    } else {
      const il::ContinuousBcModel m = il::load_continuous_bc(b / "bc.h5");
      EXPECT_EQ(m.history.train_transitions, seen);
      EXPECT_TRUE(m.history.overlapping_split);
    }
    EXPECT_EQ(load_irl_config(b / "config.toml").tril.stopping, il::TrilStopping::kFixed);
    fs::remove_all(b);
  }
}

// [tril] stopping = "kfold" through the pipeline: the folds are the non-test episodes, the chosen
// count is recorded in result.json and is what π0 trained; Box actions refuse it in one line.
TEST(BcMethod, KFoldStoppingRecordsItsChoice) {
  IrlConfig c = small_config();
  c.method = "bc";
  c.tril.max_iterations = 400;
  c.tril.eval_every = 100;
  c.tril.folds = 3;
  c.test_fraction = 0.25;
  c.tril.stopping = il::TrilStopping::kKFold;
  const Dataset data = demos(4);
  fs::path b = fresh_dir("bc_kfold");
  run_irl(data, "x", c, b);
  const json result = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(result["kfold"]["unit"], "episodes");
  EXPECT_EQ(result["kfold"]["folds"], 3);  // the 3 non-test episodes, one out at a time
  const il::TrilModel m = il::load_tril(b / "tril.h5");
  EXPECT_EQ(result["kfold"]["chosen_iterations"], m.history.best_iteration);
  EXPECT_EQ(result["bc"]["iterations_run"], m.history.best_iteration);
  const auto test_ids = result["test_episodes"].get<std::vector<int>>();
  EXPECT_EQ(m.history.train_transitions,
            data.num_transitions() - data.subset(test_ids).num_transitions());
  fs::remove_all(b);
  const Dataset box = il::fixtures::smooth_box(4, 50, 4, 0.05, 3);
  b = fresh_dir("bc_kfold_box");
  try {
    run_irl(box, "box", c, b);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"kfold\" is for discrete actions"), std::string::npos)
        << e.what();
  }
  fs::remove_all(b);
}

}  // namespace
}  // namespace batchirl
