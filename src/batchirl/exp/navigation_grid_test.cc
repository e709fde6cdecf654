// Table 5.4.1 as a grid: HypercubeNav envs with the hand-crafted expert, gmmil cells beside bc,
// the time-to-goal column and table-5-4-1.md, and the parse errors of gmmil and the expert name.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/io.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/exp/cluster.h"
#include "batchirl/exp/experiment.h"
#include "batchirl/exp/report.h"
#include "batchirl/exp/test_util.h"
#include "batchirl/il/hypercube.h"
#include "batchirl/rl/rollout.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

using exp_test::fresh_dir;

json nav_grid() {
  return {{"envs", {"HypercubeNav-d5-v0"}},
          {"sizes", {3}},
          {"methods", {"gmmil", "bc"}},
          {"seeds", {2}},
          {"eval", {{"episodes", 20}}},
          {"demos", {{"heldout_episodes", 3}}},
          // Small enough to run in seconds; the numbers are checked against each other, not a
          // level of skill.
          {"gmmil",
           {{"iterations", 3},
            {"eval_episodes", 5},
            {"trpo", {{"batch_steps", 400}, {"hidden", {16}}, {"vf_hidden", {16}}}}}},
          {"irl", {{"tril", {{"max_iterations", 300}}}}}};
}

std::string nav_parse_error(const json& j) { return exp_test::parse_error(j, "nav.toml"); }

TEST(NavigationGrid, ParsesGmmilAndTheHandCraftedExpert) {
  const ExperimentConfig c = experiment_from_json(nav_grid(), "nav.toml");
  EXPECT_EQ(c.expert_path("HypercubeNav-d5-v0"), kHandCraftedExpert);
  EXPECT_TRUE(uses_hand_crafted_expert(c, "HypercubeNav-d5-v0"));
  EXPECT_NO_THROW(check_experts_exist(c));  // no model file to find
  const std::vector<Cell> cells = expand_grid(c);
  ASSERT_EQ(cells.size(), 2u);
  const il::GmmilSettings g = cell_gmmil_settings(c, cells[0]);
  EXPECT_EQ(g.seed, 2u);
  EXPECT_EQ(g.iterations, 3);
  EXPECT_EQ(g.trpo.batch_steps, 400);
  EXPECT_TRUE(g.quiet);
  EXPECT_EQ(c.shared_settings().at("gmmil"), nav_grid()["gmmil"]);
  // The committed grid: 6 envs × gmmil, bc × 5 trials.
  const fs::path repo = fs::path(BATCHIRL_TEST_DATA).parent_path().parent_path();
  const ExperimentConfig t = load_experiment(repo / "experiments/table-5-4-1.toml");
  EXPECT_EQ(expand_grid(t).size(), 6u * 2u * 5u);
  EXPECT_EQ(cell_gmmil_settings(t, expand_grid(t)[0]).iterations, 100);
  // Figure 5.4.1's MountainCar panel: GMMIL at its defaults beside BC and random.
  const ExperimentConfig f = load_experiment(repo / "experiments/figure-5-4-1.toml");
  EXPECT_EQ(expand_grid(f).size(), 4u * 3u * 5u);
  EXPECT_EQ(cell_gmmil_settings(f, expand_grid(f)[0]).iterations, il::GmmilSettings{}.iterations);
  // Its Reacher panel (where MuJoCo is built): GMMIL (200 iterations) and BC at 4 sizes × 5
  // trials.
  const std::vector<std::string> ids = env_ids();
  if (std::find(ids.begin(), ids.end(), "Reacher-v5") != ids.end()) {
    const ExperimentConfig r = load_experiment(repo / "experiments/figure-5-4-1-reacher.toml");
    EXPECT_EQ(r.methods, (std::vector<std::string>{"gmmil", "bc"}));
    EXPECT_EQ(expand_grid(r).size(), 4u * 2u * 5u);
    EXPECT_EQ(cell_gmmil_settings(r, expand_grid(r)[0]).iterations, 200);
  }
}

TEST(NavigationGrid, BadGmmilTablesAndExpertsNameTheField) {
  json j = nav_grid();
  j["gmmil"]["seed"] = 4;
  EXPECT_NE(nav_parse_error(j).find("gmmil.seed: set per cell"), std::string::npos)
      << nav_parse_error(j);
  j = nav_grid();
  j["gmmil"]["iterations"] = 0;
  EXPECT_NE(nav_parse_error(j).find("iterations"), std::string::npos) << nav_parse_error(j);
  j = nav_grid();
  j["gmmil"]["no_such_key"] = 1;
  EXPECT_NE(nav_parse_error(j).find("no_such_key"), std::string::npos) << nav_parse_error(j);
  j = nav_grid();
  j["methods"] = {"bc"};
  EXPECT_NE(nav_parse_error(j).find("no cell runs gmmil"), std::string::npos) << nav_parse_error(j);
  j = nav_grid();
  j["variants"] = {{"short", {{"tril", {{"max_iterations", 10}}}}}};
  EXPECT_NE(nav_parse_error(j).find("without [variants]"), std::string::npos) << nav_parse_error(j);
  j = nav_grid();
  j["envs"] = {"CartPole-v0"};
  j["experts"] = {{"CartPole-v0", "hand-crafted"}};
  EXPECT_NE(nav_parse_error(j).find("the hand-crafted expert is the HypercubeNav envs'"),
            std::string::npos)
      << nav_parse_error(j);
  j = nav_grid();
  j["envs"] = {"Sepsis-Sim-v2"};
  j["irl"]["test_fraction"] = 0.2;
  EXPECT_NE(nav_parse_error(j).find("gmmil learns in a simulator"), std::string::npos)
      << nav_parse_error(j);
  ExperimentConfig c = experiment_from_json(nav_grid(), "nav.toml");
  const fs::path dir = fresh_dir("nav_data");
  save_dataset(dir / "d.h5", il::hypercube_expert_demos("HypercubeNav-d5-v0", 4, 0));
  try {
    use_dataset(c, dir / "d.h5");
    ADD_FAILURE() << "gmmil ran on a prepared dataset";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gmmil learns in a simulator"), std::string::npos);
  }
  fs::remove_all(dir);
}

// The hand-crafted expert acts on the true state: rolled out on the state it takes exactly the
// steps il/hypercube.h counts for it; on the noisy observation (δ = 1) it wastes steps.
TEST(NavigationGrid, ExpertRollsOutOnTheState) {
  const std::string id = "HypercubeNav-d50-Noise1-v0";
  auto env = make_env(id);
  const auto expert = il::hypercube_expert_policy(id);
  RolloutSettings rs;
  rs.episodes = 20;
  rs.seed = 77;
  rs.act_on_state = true;
  const ReturnStats on_state = rollout_returns(*env, *expert, rs);
  const il::TimeToGoal t = il::hypercube_expert_time_to_goal(id, 20, 77);
  EXPECT_DOUBLE_EQ(-on_state.mean, t.mean_steps);
  rs.act_on_state = false;
  const ReturnStats on_obs = rollout_returns(*env, *expert, rs);
  // Noise makes it misread which group lags and step into a finished side now and then.
  EXPECT_LT(on_obs.mean, on_state.mean - 1);
  // A policy whose width is not the state's is refused when it acts on the state.
  auto d5 = make_env("HypercubeNav-d5-Nuisance-v0");  // state 10 wide, like its observation
  rs.act_on_state = true;
  EXPECT_THROW(rollout_returns(*d5, *expert, rs), Error);
}

class NavigationGridRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fresh_dir("nav_grid"));
    const ExperimentConfig c = experiment_from_json(nav_grid(), "nav.toml");
    ExperimentOptions o;
    o.out = *dir_ / "out";
    o.quiet = true;
    auto cluster = make_local_cluster();
    result_ = new ExperimentResult(run_experiment(c, o, *cluster));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete result_;
  }
  static json eval_of(const std::string& method) {
    return json::parse(
        read_text_file(*dir_ / "out/HypercubeNav-d5-v0/3" / method / "seed-2/eval.json"));
  }
  static fs::path* dir_;
  static ExperimentResult* result_;
};
fs::path* NavigationGridRun::dir_ = nullptr;
ExperimentResult* NavigationGridRun::result_ = nullptr;

TEST_F(NavigationGridRun, CellsRecordTimeToGoalAgainstTheHandCraftedExpert) {
  EXPECT_EQ(result_->ran, 2);
  // The demonstrations are the hand-crafted expert's from the trial's start seeds.
  const Dataset demos = load_dataset(*dir_ / "out/demos/HypercubeNav-d5-v0/seed-2.h5");
  const Dataset want = il::hypercube_expert_demos("HypercubeNav-d5-v0", 3, 2 * kTrialSeedStride);
  EXPECT_EQ(demos.actions, want.actions);
  const il::TimeToGoal expert =
      il::hypercube_expert_time_to_goal("HypercubeNav-d5-v0", 20, 2 * kTrialSeedStride + 500000);
  for (const char* method : {"gmmil", "bc"}) {
    SCOPED_TRACE(method);
    const json e = eval_of(method);
    ASSERT_TRUE(e.contains("time_to_goal"));
    const json& t = e["time_to_goal"];
    // Reward −1 a step until the goal or the limit: steps are minus the return.
    EXPECT_DOUBLE_EQ(t["mean_steps"].get<double>(), -e["mean_return"].get<double>());
    EXPECT_DOUBLE_EQ(t["expert_mean_steps"].get<double>(), expert.mean_steps);
    EXPECT_DOUBLE_EQ(-e["expert_return"].get<double>(), expert.mean_steps);
    EXPECT_DOUBLE_EQ(t["normalized"].get<double>(),
                     t["mean_steps"].get<double>() / expert.mean_steps);
    EXPECT_GE(t["reached_fraction"].get<double>(), 0.0);
    EXPECT_LE(t["reached_fraction"].get<double>(), 1.0);
    EXPECT_EQ(e["irl"]["stop_reason"], "n/a");
  }
  const json g = eval_of("gmmil");
  EXPECT_EQ(g["irl"]["gmmil_iterations"], 3);
  EXPECT_FALSE(g.contains("iterations"));  // no apprenticeship loop to roll out
  EXPECT_FALSE(g.contains("transfer"));
  // The cell is a gmmil run directory: its policy file and per-iteration history.
  const fs::path cell = *dir_ / "out/HypercubeNav-d5-v0/3/gmmil/seed-2";
  EXPECT_TRUE(fs::exists(cell / "policies/gmmil.h5"));
  EXPECT_EQ(json::parse(read_text_file(cell / "result.json"))["history"].size(), 3u);
}

TEST_F(NavigationGridRun, RerunSkipsFinishedGmmilCellsAndTheTableQuotesTheThesis) {
  // A gmmil cell counts as done with the settings as run (TRPO's target_return is NaN, which a
  // numeric comparison would never find equal).
  const ExperimentConfig c = experiment_from_json(nav_grid(), "nav.toml");
  for (const Cell& cell : expand_grid(c)) {
    EXPECT_EQ(cell_status(c, *dir_ / "out", cell).state, CellState::kDone) << cell.method;
  }
  json changed = nav_grid();
  changed["gmmil"]["iterations"] = 4;
  const ExperimentConfig c2 = experiment_from_json(changed, "nav.toml");
  const CellStatus st = cell_status(c2, *dir_ / "out", expand_grid(c2)[0]);
  EXPECT_EQ(st.state, CellState::kStale);
  EXPECT_EQ(st.differs, "/iterations");

  const std::string table = read_text_file(*dir_ / "out/table-5-4-1.md");
  EXPECT_NE(table.find("| HypercubeNav-d5-v0 | 3 | gmmil | 1 |"), std::string::npos) << table;
  EXPECT_NE(table.find("1.11 ± 0.03"), std::string::npos);  // the thesis's GMMIL at d = 5
  EXPECT_NE(table.find("1.29 ± 0.13"), std::string::npos);  // and its BC
  const std::string csv = read_text_file(*dir_ / "out/summary.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_TRUE(header.ends_with(",time_to_goal_mean,time_to_goal_se")) << header;
  const std::vector<ReportRow> rows = aggregate_runs(*dir_ / "out");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].method, "gmmil");
  EXPECT_DOUBLE_EQ(rows[0].time_to_goal.mean,
                   eval_of("gmmil")["time_to_goal"]["normalized"].get<double>());
}

}  // namespace
}  // namespace batchirl
