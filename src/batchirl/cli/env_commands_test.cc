// `batchirl env verify|list|rollout` through the real binary: exit codes, messages and files.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/data/io.h"

namespace batchirl {
namespace {

class EnvCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() / ("batchirl_env_cli_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Runs the CLI with args; returns the exit code and leaves stdout+stderr in output_.
  int run(const std::string& args) {
    test_util::CliRun r = test_util::run_cli(args, dir_);
    output_ = std::move(r.output);
    return r.code;
  }

  std::filesystem::path dir_;
  std::string output_;
};

const std::string kData = std::string(BATCHIRL_TEST_DATA) + "/gymnasium/";

TEST_F(EnvCliTest, VerifyGoodFileExitsZero) {
  EXPECT_EQ(run("env verify --env CartPole-v1 " + kData + "CartPole-v1.csv"), 0) << output_;
  EXPECT_NE(output_.find("339 rows checked, 0 mismatches"), std::string::npos) << output_;
  EXPECT_EQ(run("env verify --env Acrobot-v1 " + kData + "Acrobot_edge.csv"), 0) << output_;
}

TEST_F(EnvCliTest, VerifyTamperedFileExitsOne) {
  std::string text = read_text_file(kData + "CartPole-v1.csv");
  // Change one next_state value of the first row (x' = 0.007826481104349402) in its last digit.
  const std::string from = ",0.007826481104349402,";
  const auto pos = text.find(from);
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, from.size(), ",0.007826481104349403,");
  const std::string path = (dir_ / "tampered.csv").string();
  write_text_atomically(path, text);
  EXPECT_EQ(run("env verify --env CartPole-v1 " + path), 1) << output_;
  EXPECT_NE(output_.find("339 rows checked, 1 mismatches"), std::string::npos) << output_;
  EXPECT_NE(output_.find("line 2 (t=0, action 0): next_state_0"), std::string::npos) << output_;
}

TEST_F(EnvCliTest, VerifyMalformedFileExitsTwo) {
  const std::string path = (dir_ / "bad.csv").string();
  write_text_atomically(
      path,
      "t,state_0,state_1,action,reward,terminated,next_state_0,next_state_1,truncated\n"
      "0,-0.5,oops,1,-1.0,0,-0.5,0.0,0\n");
  EXPECT_EQ(run("env verify --env MountainCar-v0 " + path), 2) << output_;
  EXPECT_NE(output_.find("batchirl: error: " + path + ": line 2: column 'state_1'"),
            std::string::npos)
      << output_;
  EXPECT_EQ(run("env verify --env Nope-v0 " + path), 2);
  EXPECT_NE(output_.find("unknown environment id 'Nope-v0'"), std::string::npos) << output_;
}

TEST_F(EnvCliTest, ListPrintsEveryEnv) {
  EXPECT_EQ(run("env list"), 0) << output_;
  EXPECT_NE(output_.find("CartPole-v0"), std::string::npos);
  EXPECT_NE(output_.find("Acrobot-v1"), std::string::npos);
  EXPECT_NE(output_.find("-110"), std::string::npos) << output_;
}

TEST_F(EnvCliTest, RolloutWritesDatasetAndRejectsBadInput) {
  const std::string out = (dir_ / "r.h5").string();
  ASSERT_EQ(run("env rollout --env Acrobot-v1 --episodes 2 --seed 3 --out " + out), 0) << output_;
  Dataset d = load_dataset(out);
  EXPECT_EQ(d.num_episodes(), 2);
  EXPECT_EQ(d.env_id, "Acrobot-v1");
  EXPECT_EQ(d.obs_dim(), 6);
  const std::string bad = (dir_ / "x.h5").string();
  EXPECT_EQ(run("env rollout --env Nope-v0 --out " + bad), 2);
  EXPECT_EQ(run("env rollout --env CartPole-v0 --policy missing.h5 --out " + bad), 2);
  EXPECT_EQ(run("env rollout --env CartPole-v0 --episodes 0 --out " + bad), 2);
  EXPECT_FALSE(std::filesystem::exists(bad));
}

// --policy takes any policy file batchirl writes: the committed expert (a Q-network) balances
// CartPole-v0 for the full 200 steps, and a model for another env is refused.
TEST_F(EnvCliTest, RolloutLoadsModelFiles) {
  const std::string expert = std::string(BATCHIRL_TEST_DATA) + "/../../models/experts/CartPole-v0/model.h5";
  const std::string out = (dir_ / "e.h5").string();
  ASSERT_EQ(run("env rollout --env CartPole-v0 --policy " + expert + " --episodes 2 --seed 5 --out " +
                out),
            0)
      << output_;
  const Dataset d = load_dataset(out);
  EXPECT_EQ(d.num_transitions(), 400);
  EXPECT_EQ(run("env rollout --env MountainCar-v0 --policy " + expert + " --out " +
                (dir_ / "m.h5").string()),
            2);
  EXPECT_NE(output_.find("does not fit MountainCar-v0"), std::string::npos) << output_;
}

}  // namespace
}  // namespace batchirl
