// Sepsis-Sim-v2 through the real binary: clinician cohorts (`demos --policy clinician`), a run on
// them, and `eval`'s exact true values.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/data/io.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;

class SepsisCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("batchirl_sepsis_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  int run(const std::string& args) {
    test_util::CliRun r = test_util::run_cli(args, dir_);
    output_ = std::move(r.output);
    return r.code;
  }

  fs::path dir_;
  std::string output_;
};

TEST_F(SepsisCliTest, ClinicianCohortsRunAndTrueValues) {
  const std::string out = (dir_ / "demos").string();
  ASSERT_EQ(
      run("demos --env Sepsis-Sim-v2 --policy clinician --episodes 10,60 --seed 5 --out " + out), 0)
      << output_;
  const Dataset small = load_dataset(out + "/Sepsis-Sim-v2-10.h5");
  const Dataset d = load_dataset(out + "/Sepsis-Sim-v2-60.h5");
  EXPECT_EQ(d.env_id, "Sepsis-Sim-v2");
  EXPECT_EQ(d.num_episodes(), 60);
  EXPECT_EQ(d.obs_dim(), 7);  // diabetes stays hidden
  EXPECT_EQ(small.observations, d.first_n_episodes(10).observations);
  for (int e = 0; e < d.num_episodes(); ++e) {
    const int64_t last = d.episode_end(e) - 1;
    EXPECT_LE(d.episode_length(e), 20);
    // Ends at death or discharge (±1, terminated) or after 20 steps (truncated, 0).
    if (d.terminated[last]) {
      EXPECT_EQ(std::abs(d.rewards[last]), 1.0);
    } else {
      EXPECT_EQ(d.truncated[last], 1);
      EXPECT_EQ(d.episode_length(e), 20);
    }
  }
  // The same seed, the same cohort.
  ASSERT_EQ(run("demos --env Sepsis-Sim-v2 --policy clinician --episodes 10 --seed 5 --out " +
                (dir_ / "again").string()),
            0);
  EXPECT_EQ(load_dataset((dir_ / "again/Sepsis-Sim-v2-10.h5").string()).actions, small.actions);

  // A run of the random method on the cohort, then eval: the exact values are in the JSON.
  write_text_atomically(dir_ / "q.toml", "quiet = true\n");
  const std::string rd = (dir_ / "run").string();
  ASSERT_EQ(run("irl --data " + out + "/Sepsis-Sim-v2-60.h5 --method random --config " +
                (dir_ / "q.toml").string() + " --out " + rd),
            0)
      << output_;
  ASSERT_EQ(run("eval --env Sepsis-Sim-v2 --run " + rd + " --episodes 50 --json"), 0) << output_;
  const auto j = nlohmann::json::parse(output_);
  EXPECT_EQ(j["true_value_horizon"], 20);
  for (const char* g : {"gamma_0.99", "gamma_1"}) {
    const std::string k = std::string("true_value_") + g;
    ASSERT_TRUE(j.contains(k)) << j.dump();
    EXPECT_EQ(j[k], j["random_" + k]);  // the random method samples uniformly
    EXPECT_GT(j["optimal_" + k].get<double>(), j["clinician_" + k].get<double>());
    EXPECT_GT(j["clinician_" + k].get<double>(), j[k].get<double>());
  }
  ASSERT_EQ(run("eval --env Sepsis-Sim-v2 --run " + rd + " --episodes 5"), 0) << output_;
  EXPECT_NE(output_.find("true value (exact, 20 steps)"), std::string::npos) << output_;
}

TEST_F(SepsisCliTest, DemosNeedsExactlyOneOfModelAndPolicy) {
  const std::string out = " --out " + (dir_ / "d").string();
  EXPECT_EQ(run("demos --env Sepsis-Sim-v2 --episodes 1" + out), 2);
  EXPECT_NE(output_.find("demos: give exactly one of --model FILE or --policy clinician"),
            std::string::npos)
      << output_;
  EXPECT_EQ(run("demos --env Sepsis-Sim-v2 --policy clinician --model m.h5 --episodes 1" + out), 2);
  EXPECT_NE(output_.find("exactly one of"), std::string::npos) << output_;
  EXPECT_EQ(run("demos --env Sepsis-Sim-v2 --policy doctor --episodes 1" + out), 2);
  EXPECT_NE(output_.find("unknown policy 'doctor' (known: clinician, expert, softmax)"),
            std::string::npos)
      << output_;
  EXPECT_EQ(run("demos --env CartPole-v0 --policy clinician --episodes 1" + out), 2);
  EXPECT_NE(output_.find("Sepsis-Sim-v2's behaviour policy; CartPole-v0 has none"),
            std::string::npos)
      << output_;
}

// `irl --task` maps a mimic_sepsis cohort (the synthetic one of the test data) as `data` does; the
// task is recorded as the run's env_id. Elsewhere the flag is an error, not ignored.
TEST_F(SepsisCliTest, IrlTaskMapsAMimicCohort) {
  const std::string cohort =
      (fs::path(BATCHIRL_TEST_DATA) / "mimic_sepsis/sepsis_final_data_withTimes.csv").string();
  ASSERT_EQ(run("irl --data " + cohort + " --method bc --task full25 --quiet --out " +
                (dir_ / "full25").string()),
            0)
      << output_;
  const auto r = nlohmann::json::parse(read_text_file(dir_ / "full25" / "result.json"));
  EXPECT_EQ(r["env_id"], "mimic-sepsis-full25");
  EXPECT_EQ(
      run("irl --data " + cohort + " --method bc --task vaso7 --out " + (dir_ / "bad").string()),
      2);
  EXPECT_NE(output_.find("vaso7"), std::string::npos) << output_;
  save_dataset(dir_ / "d.h5", load_dataset(fs::path(BATCHIRL_TEST_DATA) /
                                           "datasets/d4rl_cartpole_v1_sample.hdf5"));
  EXPECT_EQ(run("irl --data " + (dir_ / "d.h5").string() + " --method bc --task full25 --out " +
                (dir_ / "bad").string()),
            2);
  EXPECT_NE(output_.find("--task and --keep-dose-features apply to mimic-sepsis cohorts, this is "
                         "d4rl"),
            std::string::npos)
      << output_;
  EXPECT_FALSE(fs::exists(dir_ / "bad" / "result.json"));
}

}  // namespace
}  // namespace batchirl
