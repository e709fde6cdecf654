// `batchirl transfer` through the real binary: JSON keys, one-line errors with exit code 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/data/io.h"
#include "batchirl/exp/transfer.h"
#include "batchirl/methods/run_reward.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/expert_preset.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;

// A tiny tril+dsfn run and a tril run, made once for the whole suite.
class TransferCliTest : public ::testing::Test {
 protected:
  // Made through the binary: a run written by the test binary would record the test-only methods'
  // tables in config.toml, which the CLI does not know.
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("batchirl_transfer_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    save_dataset(dir_ / "demos.h5", test_util::demos(3));
    write_text_atomically(dir_ / "tiny.toml",
                          "quiet = true\n[tril]\nmax_iterations = 300\n[dsfn]\nmax_iterations = "
                          "300\n[dqn]\nmax_iterations = 300\n[al]\nmax_iterations = 1\n"
                          "stop_rule = \"none\"\n");
    for (const char* m : {"tril+dsfn", "tril"}) {
      const std::string name = std::string(m) == "tril" ? "tril" : "tril_dsfn";
      const test_util::CliRun r = test_util::run_cli(
          "irl --data " + (dir_ / "demos.h5").string() + " --method " + m + " --config " +
              (dir_ / "tiny.toml").string() + " --out " + (dir_ / name).string(),
          dir_);
      ASSERT_EQ(r.code, 0) << r.output;
    }
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  int run(const std::string& args) {
    test_util::CliRun r = test_util::run_cli(args, dir_);
    output_ = std::move(r.output);
    return r.code;
  }
  // The one error line: "batchirl: error: ..." and nothing else.
  void expect_one_line_error(const std::string& what) {
    EXPECT_EQ(output_.rfind("batchirl: error: ", 0), 0u) << output_;
    EXPECT_EQ(output_.find('\n'), output_.size() - 1) << output_;
    EXPECT_NE(output_.find(what), std::string::npos) << output_;
  }

  static inline fs::path dir_;
  std::string output_;
};

TEST_F(TransferCliTest, ShortRunPrintsJson) {
  const std::string run_dir = (dir_ / "tril_dsfn").string();
  ASSERT_EQ(run("transfer --env CartPole-v0 --run " + run_dir +
                " --steps 2000 --episodes 3 --seed 4 --json --quiet"),
            0)
      << output_;
  const std::string last = output_.substr(output_.find_last_of('\n', output_.size() - 2) + 1);
  const auto j = nlohmann::json::parse(last);
  for (const char* k : {"mean_return", "std_return", "normalized_return", "reward", "steps",
                        "seconds", "env", "run", "seed", "features", "dqn"})
    EXPECT_TRUE(j.contains(k)) << k << " in " << last;
  EXPECT_EQ(j["reward"], "learned");
  EXPECT_EQ(j["steps"], 2000);
  EXPECT_EQ(j["env"], "CartPole-v0");
  EXPECT_EQ(j["seed"], 4);
  EXPECT_EQ(j["method"], "tril+dsfn");
  EXPECT_EQ(j["dqn"]["stopping_rule_fired"], false);
  EXPECT_GT(j["mean_return"].get<double>(), 0.0);
  EXPECT_EQ(j["features"].get<std::string>().rfind("tril", 0), 0u) << j["features"];
}

// The learned reward is rescaled on the batch the run's method saw — the file's first
// data_episodes episodes less the test ones — so a grid cell's transfer does not depend on how
// many more episodes its recording holds.
TEST_F(TransferCliTest, RewardScaleIsMeasuredOnTheRunsOwnEpisodes) {
  const fs::path run_dir = dir_ / "tril_dsfn";
  const RunReward rr = load_run_reward(run_dir, "CartPole-v0");
  ASSERT_EQ(rr.data_episodes, 3);
  const Dataset seen = load_dataset(dir_ / "demos.h5").subset(rr.seen_episodes);
  ASSERT_EQ(seen.num_episodes(), 3);  // test_fraction 0: no test episodes to leave out
  RowMatrixD f;
  rr.phi->features(seen.observations, seen.actions, f);
  const double by_hand = 1.0 / (f * rr.w).cwiseAbs().mean();
  auto scale_of = [](const fs::path& run) {
    TransferRunOptions o;
    o.env_id = "CartPole-v0";
    o.run_dir = run;
    o.dqn = rl::expert_preset("CartPole-v0");
    o.dqn.max_steps = 50;
    o.dqn.quiet = true;
    o.episodes = 1;
    return run_transfer(o)["reward_scale"].get<double>();
  };
  EXPECT_DOUBLE_EQ(scale_of(run_dir), by_hand);

  // The same run pointed at a longer recording that starts with its 3 episodes: same scale.
  const Dataset longer = test_util::demos(6);
  ASSERT_EQ(longer.first_n_episodes(3).observations, load_dataset(dir_ / "demos.h5").observations);
  save_dataset(dir_ / "demos6.h5", longer);
  const fs::path copy = dir_ / "tril_dsfn_longer";
  fs::remove_all(copy);
  fs::copy(run_dir, copy, fs::copy_options::recursive);
  nlohmann::json result = nlohmann::json::parse(read_text_file(copy / "result.json"));
  result["data"] = (dir_ / "demos6.h5").string();
  write_text_atomically(copy / "result.json", result.dump());
  EXPECT_DOUBLE_EQ(scale_of(copy), by_hand);
  // A run recorded without data_episodes (before it was written) falls back to the whole file.
  result.erase("data_episodes");
  write_text_atomically(copy / "result.json", result.dump());
  EXPECT_NE(scale_of(copy), by_hand);
  fs::remove_all(copy);
}

TEST_F(TransferCliTest, BadInputIsOneLineAndExitTwo) {
  EXPECT_EQ(run("transfer --env CartPole-v0 --run " + (dir_ / "tril").string() + " --steps 10"), 2);
  expect_one_line_error("method tril learns no reward");
  EXPECT_EQ(run("transfer --env CartPole-v0 --run " + (dir_ / "nope").string() + " --steps 10"), 2);
  expect_one_line_error("no such directory");
  EXPECT_EQ(run("transfer --env CartPole-v0 --run " + (dir_ / "tril_dsfn").string() +
                " --reward best --steps 10"),
            2);
  expect_one_line_error("--reward: unknown 'best'");
  EXPECT_EQ(run("transfer --env Acrobot-v1 --run " + (dir_ / "tril_dsfn").string() + " --steps 10"),
            2);
  expect_one_line_error("not Acrobot-v1");
}

// A `batchirl gmmil` run directory (its config.toml has GMMIL's keys, which an irl config rejects):
// refused for what it is, not for its first unknown key.
TEST_F(TransferCliTest, GmmilRunIsRefusedAsLearningNoFixedReward) {
  const fs::path gmmil = dir_ / "gmmil";
  fs::create_directories(gmmil);
  write_text_atomically(gmmil / "config.toml", "iterations = 3\ncheckpoint_every = 10\n");
  write_text_atomically(gmmil / "result.json", R"({"method": "gmmil", "env": "CartPole-v0"})");
  EXPECT_EQ(run("transfer --env CartPole-v0 --run " + gmmil.string() + " --steps 10"), 2);
  expect_one_line_error("method gmmil learns no fixed reward");
}

}  // namespace
}  // namespace batchirl
