// The sepsis study's grids (Table 4.5.2): a Sepsis-Sim-v2 clinician cohort end to end (test
// patients disjoint from training and selection, exact true values, the transfer value equal to a
// direct value iteration on the run's w), a prepared dataset with --data (the committed synthetic
// mimic_sepsis cohort), the table, and the reward figure (Figure 4.5.2).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/env/sepsis_mdp.h"
#include "batchirl/eval/sepsis.h"
#include "batchirl/eval/transfer.h"
#include "batchirl/exp/cluster.h"
#include "batchirl/exp/experiment.h"
#include "batchirl/exp/report.h"
#include "batchirl/exp/reward_figure.h"
#include "batchirl/exp/test_util.h"
#include "batchirl/methods/run_reward.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kSepsisRepo = fs::path(BATCHIRL_TEST_DATA).parent_path().parent_path();

using exp_test::fresh_dir;

// Every stage short: the numbers say nothing about the methods.
json tiny_irl(double test_fraction) {
  return {{"test_fraction", test_fraction},
          {"tril", {{"max_iterations", 200}, {"eval_every", 100}}},
          {"dsfn", {{"max_iterations", 100}, {"eval_every", 100}}},
          {"dqn", {{"max_iterations", 100}, {"val_check_every", 100}}},
          {"al", {{"max_iterations", 1}}},
          {"baseline", {{"features", "tril"}, {"pi0", "tril"}}}};
}

std::set<int> ids(const json& list) {
  std::set<int> out;
  for (const json& x : list) out.insert(x.get<int>());
  return out;
}

class SepsisGrid : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fresh_dir("sepsis_grid"));
    const json grid = {{"envs", {"Sepsis-Sim-v2"}},
                       {"sizes", {40}},
                       {"methods", {"tril+dsfn", "bc"}},
                       {"seeds", {1}},
                       {"irl", tiny_irl(0.25)}};
    const ExperimentConfig c = experiment_from_json(grid, "sepsis.toml");
    ExperimentOptions o;
    o.out = *dir_ / "out";
    o.quiet = true;
    auto cluster = make_local_cluster();
    run_experiment(c, o, *cluster);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static fs::path cell(const std::string& method) {
    return *dir_ / "out" / "Sepsis-Sim-v2/40" / method / "seed-1";
  }
  static fs::path* dir_;
};
fs::path* SepsisGrid::dir_ = nullptr;

TEST_F(SepsisGrid, TestPatientsAreDisjointAndScored) {
  for (const char* method : {"tril+dsfn", "bc"}) {
    const json e = json::parse(read_text_file(cell(method) / "eval.json"));
    const json result = json::parse(read_text_file(cell(method) / "result.json"));
    const std::set<int> test = ids(result["test_episodes"]);
    const std::set<int> train = ids(result["train_episodes"]);
    const std::set<int> val = ids(result["validation_episodes"]);
    EXPECT_EQ(test.size(), 10u) << method;  // 0.25 of 40 patients
    EXPECT_EQ(e["test_patients"], 10) << method;
    EXPECT_EQ(train.size() + val.size() + test.size(), 40u) << method;
    for (int t : test) EXPECT_FALSE(train.contains(t) || val.contains(t)) << method << " " << t;
    ASSERT_TRUE(e["test_top1"].is_number()) << e.dump();
    ASSERT_TRUE(e["test_top3"].is_number()) << e.dump();  // 8 actions: top-3 is defined
    EXPECT_GE(e["test_top3"].get<double>(), e["test_top1"].get<double>());
    EXPECT_TRUE(e["mean_return"].is_null());  // no rollouts: the values are exact
    ASSERT_TRUE(e.contains("sepsis")) << e.dump();
    const json& s = e["sepsis"];
    for (const char* k : {"true_value_gamma_0.99", "true_value_gamma_1",
                          "clinician_true_value_gamma_0.99", "optimal_true_value_gamma_1"}) {
      EXPECT_TRUE(s[k].is_number()) << method << " " << k;
    }
    EXPECT_NEAR(s["optimal_true_value_gamma_0.99"].get<double>(), 0.524, 1e-3);
    EXPECT_NEAR(s["clinician_true_value_gamma_0.99"].get<double>(), 0.434, 1e-3);
    EXPECT_LE(s["true_value_gamma_0.99"].get<double>(),
              s["optimal_true_value_gamma_0.99"].get<double>() + 1e-12);
    // The cohort is the clinician's: its recorded episodes come from the grid's demos cache.
    EXPECT_EQ(e["demos"], "demos/Sepsis-Sim-v2/seed-1.h5");
  }
  const json bc = json::parse(read_text_file(cell("bc") / "eval.json"));
  EXPECT_FALSE(bc["sepsis"].contains("transfer_value_gamma_0.99"));  // bc learns no reward
  EXPECT_FALSE(fs::exists(*dir_ / "out/demos/Sepsis-Sim-v2/seed-1-heldout.h5"));
}

TEST_F(SepsisGrid, TransferValueIsValueIterationOnTheRunsReward) {
  const json e = json::parse(read_text_file(cell("tril+dsfn") / "eval.json"));
  const json& s = e["sepsis"];
  const RunReward reward = load_run_reward(cell("tril+dsfn"), "Sepsis-Sim-v2");
  const sepsis::SepsisMdp mdp;
  // Directly: r(o, a) = wᵀφ(o, a) for the 720 observations, value iteration at γ 0.99 (a
  // positive rescaling changes no greedy policy), the exact value of its greedy policy.
  RowMatrixD r(sepsis::kNumObsStates, sepsis::kNumActions);
  const RowMatrixF obs = sepsis_observation_rows();
  RowMatrixD f;
  for (int a = 0; a < sepsis::kNumActions; ++a) {
    const std::vector<int32_t> actions(sepsis::kNumObsStates, a);
    reward.phi->features(obs, actions, f);
    r.col(a) = f * reward.w;
  }
  const sepsis::ValueIterationResult vi = sepsis::value_iteration(mdp, r / r.cwiseAbs().maxCoeff());
  const sepsis::PolicyTable greedy = sepsis::deterministic_policy(vi.policy);
  EXPECT_NEAR(s["transfer_value_gamma_0.99"].get<double>(),
              sepsis::episode_value(mdp, greedy, 0.99), 1e-12);
  EXPECT_NEAR(s["transfer_value_gamma_1"].get<double>(), sepsis::episode_value(mdp, greedy, 1.0),
              1e-12);
  // At γ = 1 the value is P(discharge) − P(death) within the 20 steps.
  const SepsisOutcomes o = sepsis_outcomes(mdp, greedy);
  EXPECT_NEAR(s["transfer_value_gamma_1"].get<double>(), o.discharge - o.death, 1e-12);
  EXPECT_DOUBLE_EQ(s["transfer_death"].get<double>(), o.death);
  EXPECT_LE(o.death + o.discharge, 1.0 + 1e-12);
  EXPECT_NEAR(sepsis_outcomes(mdp, sepsis::uniform_policy()).discharge -
                  sepsis_outcomes(mdp, sepsis::uniform_policy()).death,
              sepsis::episode_value(mdp, sepsis::uniform_policy(), 1.0), 1e-12);
  // The control: a random unit w on the same φ, seeded from the trial's transfer seed.
  const Eigen::VectorXd w = random_unit_weights(reward.phi->dim(), 1'000'000 + 700'000 + 424242);
  const json control = sepsis_transfer_values_json(mdp, sepsis_reward_table(*reward.phi, w));
  EXPECT_EQ(s["random_w_transfer_value_gamma_0.99"], control["transfer_value_gamma_0.99"]);
  EXPECT_EQ(s["random_w_transfer_value_gamma_1"], control["transfer_value_gamma_1"]);
  EXPECT_EQ(s["random_w_transfer_death"], control["transfer_death"]);
  // Its value iteration at the run's γ.
  EXPECT_EQ(s["transfer_vi_gamma"], 0.99);
}

TEST_F(SepsisGrid, SummaryAndTableHaveTheSepsisColumns) {
  const std::string csv = read_text_file(*dir_ / "out/summary.csv");
  EXPECT_NE(csv.find(",value_error_mean,value_error_se,test_patients_mean,"
                     "sepsis_true_value_gamma_0.99_mean,sepsis_true_value_gamma_0.99_se,"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find("sepsis_random_true_value_gamma_1_se\n"), std::string::npos) << csv;
  const std::vector<ReportRow> rows = aggregate_runs(*dir_ / "out");
  ASSERT_EQ(rows.size(), 2u);
  const json e = json::parse(read_text_file(cell("tril+dsfn") / "eval.json"));
  EXPECT_DOUBLE_EQ(rows[0].sepsis.at("transfer_value_gamma_1").mean,
                   e["sepsis"]["transfer_value_gamma_1"].get<double>());
  EXPECT_EQ(rows[1].sepsis.count("transfer_value_gamma_1"), 0u);  // bc
  const std::string md = read_text_file(*dir_ / "out/summary.md");
  EXPECT_NE(md.find("| true value γ 0.99 | transfer value γ 0.99 | random-w transfer γ 0.99 |\n"),
            std::string::npos)
      << md;
  const std::string table = read_text_file(*dir_ / "out/table.md");
  EXPECT_NE(table.find("## Sepsis-Sim-v2 (40 patients per trial, 10 of them test patients)"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| tril+dsfn | 1 | "), std::string::npos) << table;
  EXPECT_NE(table.find("| 79 / 90 |"), std::string::npos) << table;
  EXPECT_NE(table.find("clinician (behaviour, sees diabetes) 0.434"), std::string::npos) << table;
  EXPECT_FALSE(fs::exists(*dir_ / "out/figure.png"));  // no rollouts, no Figure 4.5.1
}

TEST_F(SepsisGrid, RewardFigureGroupsTheLevels) {
  RewardFigureOptions o;
  o.run_dir = cell("tril+dsfn");
  o.out = *dir_ / "figure";
  o.data = (*dir_ / "out/demos/Sepsis-Sim-v2/seed-1.h5").string();
  const std::vector<RewardFigurePoint> points = reward_figure_points(o);
  std::map<std::string, std::set<double>> levels;
  int64_t states = 0;
  for (const RewardFigurePoint& p : points) {
    levels[p.vital].insert(p.value);
    if (p.vital == "heart rate" && p.arm == "vasopressor") states += p.states;
    EXPECT_GE(p.recorded_share, 0.0);
    EXPECT_LE(p.recorded_share, 1.0);
    EXPECT_TRUE(std::isfinite(p.reward));
  }
  EXPECT_EQ(levels.size(), 3u);
  EXPECT_LE(levels["heart rate"].size(), 3u);
  EXPECT_LE(levels["glucose"].size(), 5u);
  EXPECT_GE(levels["glucose"].size(), 2u);
  EXPECT_GT(states, 40);  // every transition of the cohort is in one heart-rate group
  const json summary = write_reward_figure(o);
  EXPECT_EQ(summary["points"], points.size());
  const std::string csv = read_text_file(o.out / "figure.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(points.size()) + 1);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "vital,column,z,value,arm,reward,states,recorded_share");
  if (gnuplot_on_path()) {
    EXPECT_TRUE(fs::exists(o.out / "figure.png"));
    EXPECT_TRUE(fs::exists(o.out / "figure.svg"));
    EXPECT_EQ(read_text_file(o.out / "figure.gp").find(dir_->string()), std::string::npos);
  }
}

TEST(SepsisGridConfig, ClinicianCohortsNeedTestPatients) {
  json grid = {{"envs", {"Sepsis-Sim-v2"}}, {"sizes", {40}}, {"methods", {"bc"}}, {"seeds", {0}}};
  try {
    experiment_from_json(grid, "g.toml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("irl.test_fraction: must be > 0"), std::string::npos)
        << e.what();
  }
  grid["irl"] = {{"test_fraction", 0.2}};
  const ExperimentConfig c = experiment_from_json(grid, "g.toml");
  EXPECT_EQ(c.expert_path("Sepsis-Sim-v2"), "clinician");
  EXPECT_TRUE(uses_clinician(c, "Sepsis-Sim-v2"));
  check_experts_exist(c);  // no model file needed

  const ExperimentConfig table = load_experiment(kSepsisRepo / "experiments/table-4-5-2.toml");
  EXPECT_EQ(expand_grid(table).size(), 6u * 3u);
  EXPECT_EQ(table.methods,
            (std::vector<std::string>{"tril+dsfn", "lstd-mu", "scirl", "random", "tril", "bc"}));
  const IrlConfig irl = cell_irl_config(table, expand_grid(table)[3]);
  EXPECT_EQ(irl.baseline.features, "tril");
  EXPECT_EQ(irl.baseline.pi0, "tril");
  EXPECT_GT(irl.test_fraction, 0.0);

  // The figure's runs: the table's trial-0 tril+dsfn cell, with the default φ and by action.
  const ExperimentConfig fig = load_experiment(kSepsisRepo / "experiments/figure-4-5-2.toml");
  const std::vector<Cell> cells = expand_grid(fig);
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[0].relative_dir(),
            fs::path("Sepsis-Sim-v2/1000/tril+dsfn@trunk-by-action/seed-0"));
  EXPECT_EQ(cell_irl_config(fig, cells[0]).features, il::TrilFeatureMode::kTrunkByAction);
  IrlConfig same = cell_irl_config(fig, cells[1]);
  IrlConfig table_cell = cell_irl_config(table, expand_grid(table)[0]);  // tril+dsfn, seed 0
  EXPECT_EQ(to_json_value(same), to_json_value(table_cell));
  EXPECT_EQ(fig.shared_settings()["demos"], table.shared_settings()["demos"]);
}

TEST(SepsisGridData, MimicCohortWithData) {
  const fs::path dir = fresh_dir("sepsis_grid_data");
  const fs::path file = kSepsisRepo / "tests/data/mimic_sepsis/sepsis_final_data_withTimes.csv";
  json grid = {{"envs", {"Sepsis-Sim-v2"}},
               {"sizes", {1000}},
               {"methods", {"tril", "random", "tril+dsfn"}},
               {"seeds", {0, 1}},
               {"irl", tiny_irl(0.2)}};
  ExperimentConfig c = experiment_from_json(grid, "table.toml");
  use_dataset(c, file);
  EXPECT_EQ(c.envs, (std::vector<std::string>{"mimic-sepsis-vaso5"}));
  EXPECT_EQ(c.sizes, (std::vector<int>{40}));
  ExperimentOptions o;
  o.out = dir / "out";
  o.quiet = true;
  auto cluster = make_local_cluster();
  const ExperimentResult r = run_experiment(c, o, *cluster);
  EXPECT_EQ(r.cells, 6);
  EXPECT_FALSE(fs::exists(dir / "out/demos"));  // nothing recorded
  std::set<int> first_test;
  for (uint64_t seed : {0, 1}) {
    const fs::path cell = dir / "out/mimic-sepsis-vaso5/40/tril" / fmt::format("seed-{}", seed);
    const json e = json::parse(read_text_file(cell / "eval.json"));
    EXPECT_EQ(e["test_patients"], 8);
    EXPECT_TRUE(e["test_top1"].is_number());
    EXPECT_TRUE(e["test_top3"].is_number());  // 5 bins
    EXPECT_FALSE(e.contains("sepsis"));       // no simulator
    EXPECT_EQ(e["demos"], file.string());
    const json result = json::parse(read_text_file(cell / "result.json"));
    const std::set<int> test = ids(result["test_episodes"]);
    for (int t : ids(result["train_episodes"])) EXPECT_FALSE(test.contains(t));
    for (int t : ids(result["validation_episodes"])) EXPECT_FALSE(test.contains(t));
    if (seed == 0) first_test = test;
    if (seed == 1) {
      EXPECT_NE(test, first_test);  // each trial its own split
    }
  }
  const json rnd =
      json::parse(read_text_file(dir / "out/mimic-sepsis-vaso5/40/random/seed-0/eval.json"));
  EXPECT_DOUBLE_EQ(rnd["test_top1"].get<double>(), 0.2);  // k / |A|
  EXPECT_DOUBLE_EQ(rnd["test_top3"].get<double>(), 0.6);
  const std::string table = read_text_file(dir / "out/table.md");
  EXPECT_NE(table.find("## mimic-sepsis-vaso5 (40 patients per trial, 8 of them test patients)"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| random | 2 | 20.0 ± 0.0 | 60.0 ± 0.0 | 20 / 49 | n/a |"),
            std::string::npos)
      << table;
  EXPECT_EQ(read_text_file(dir / "out/experiment.json").find("\"experts\""), std::string::npos);

  // Figure 4.5.2 on the cohort: the thesis's vitals in z bins, no vasopressor vs bin 4.
  RewardFigureOptions fo;
  fo.run_dir = dir / "out/mimic-sepsis-vaso5/40/tril+dsfn/seed-0";
  fo.out = dir / "figure";
  const std::vector<RewardFigurePoint> points = reward_figure_points(fo);  // the run's data
  std::set<std::string> vitals, arms;
  std::map<std::string, int64_t> states;
  for (const RewardFigurePoint& p : points) {
    vitals.insert(p.vital);
    arms.insert(p.arm);
    states[p.vital + "/" + p.arm] += p.states;
    EXPECT_GE(p.z, -2.75);
    EXPECT_LE(p.z, 2.75);
  }
  EXPECT_EQ(vitals, (std::set<std::string>{"platelets", "mean BP", "heart rate"}));
  EXPECT_EQ(arms, (std::set<std::string>{"no vasopressor", "vasopressor (high dose)"}));
  // Each vital's groups cover every transition of the file, once per arm.
  const int64_t transitions =
      json::parse(read_text_file(fo.run_dir / "eval.json"))["demo_transitions"].get<int64_t>();
  ASSERT_EQ(states.size(), 6u);
  for (const auto& [key, count] : states) EXPECT_EQ(count, transitions) << key;

  // The table's action match needs test patients.
  grid["irl"]["test_fraction"] = 0.0;
  grid["envs"] = {"CartPole-v0"};
  ExperimentConfig no_test = experiment_from_json(grid, "table.toml");
  try {
    use_dataset(no_test, file);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("test_fraction: must be > 0"), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(SepsisGridData, ExperimentCliTakesData) {
  const fs::path dir = fresh_dir("sepsis_grid_cli");
  write_text_atomically(dir / "grid.toml",
                        "envs = [\"Sepsis-Sim-v2\"]\nsizes = [10]\nmethods = [\"bc\"]\n"
                        "seeds = [0]\nout = \"" +
                            (dir / "runs/t").string() +
                            "\"\n[irl]\ntest_fraction = 0.2\n[irl.dqn]\nmax_iterations = 100\n");
  const std::string cmd = fmt::format(
      "'{}' experiment '{}' --data '{}' --quiet > '{}' 2>&1", BATCHIRL_CLI,
      (dir / "grid.toml").string(),
      (kSepsisRepo / "tests/data/mimic_sepsis/sepsis_final_data_withTimes.csv").string(),
      (dir / "log.txt").string());
  const int status = std::system(cmd.c_str());
  const std::string log = read_text_file(dir / "log.txt");
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << log;
  // The default directory names the dataset: the grid's own cells stay apart.
  EXPECT_TRUE(fs::exists(dir / "runs/t-sepsis_final_data_withTimes/table.md")) << log;
  EXPECT_NE(log.find("table 4.5.2:"), std::string::npos) << log;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
