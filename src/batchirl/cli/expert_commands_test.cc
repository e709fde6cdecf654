// `batchirl expert train|eval` and `batchirl demos` through the real binary: outputs, exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/data/io.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/dqn_settings.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl {
namespace {

class ExpertCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("batchirl_expert_cli_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    // An untrained CartPole Q-network is a valid (if poor) model.
    rl::QPolicy p(nn::Network<float>(rl::q_architecture(4, 2, {8}), 1), std::nullopt);
    cart_model_ = (dir_ / "cart.h5").string();
    p.save(cart_model_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  int run(const std::string& args) {
    test_util::CliRun r = test_util::run_cli(args, dir_);
    output_ = std::move(r.output);
    return r.code;
  }

  std::filesystem::path dir_;
  std::string cart_model_;
  std::string output_;
};

TEST_F(ExpertCliTest, EvalPrintsJson) {
  ASSERT_EQ(
      run("expert eval --env CartPole-v0 --model " + cart_model_ + " --episodes 5 --seed 3 --json"),
      0)
      << output_;
  const auto j = nlohmann::json::parse(output_);
  EXPECT_EQ(j["env"], "CartPole-v0");
  EXPECT_EQ(j["episodes"], 5);
  EXPECT_EQ(j["seed"], 3);
  EXPECT_GE(j["mean_return"].get<double>(), 1.0);
  ASSERT_EQ(run("expert eval --env CartPole-v0 --model " + cart_model_ + " --episodes 5"), 0);
  EXPECT_NE(output_.find(" ± "), std::string::npos) << output_;
}

TEST_F(ExpertCliTest, DemosWritesOneDatasetPerSize) {
  const std::string out = (dir_ / "demos").string();
  ASSERT_EQ(run("demos --env CartPole-v0 --model " + cart_model_ +
                " --episodes 1,3 --seed 10 --out " + out),
            0)
      << output_;
  const Dataset one = load_dataset(out + "/CartPole-v0-1.h5");
  const Dataset three = load_dataset(out + "/CartPole-v0-3.h5");
  EXPECT_EQ(one.num_episodes(), 1);
  EXPECT_EQ(three.num_episodes(), 3);
  // The size-1 set is the first episode of the size-3 set (both start from reset(seed = 10)).
  EXPECT_EQ(one.observations, three.episode(0).observations);
  // Untrained CartPole policies fall over: the episodes end terminated, not truncated.
  EXPECT_EQ(three.terminated[three.episode_end(0) - 1], 1);
  EXPECT_EQ(three.truncated[three.episode_end(0) - 1], 0);
  // Starts as Gymnasium's reset(seed=10): the same as a fresh env reset with that seed.
  auto env = make_env("CartPole-v0");
  env->reset(10);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(one.observations(0, i), env->observation()[i]);
}

TEST_F(ExpertCliTest, BadInputExitsTwo) {
  EXPECT_EQ(run("expert eval --env Nope-v0 --model " + cart_model_), 2);
  EXPECT_NE(output_.find("unknown environment id"), std::string::npos) << output_;
  // A CartPole model does not fit MountainCar.
  EXPECT_EQ(run("expert eval --env MountainCar-v0 --model " + cart_model_), 2);
  EXPECT_NE(output_.find("model has 4 inputs and 2 actions but MountainCar-v0 has 2 and 3"),
            std::string::npos)
      << output_;
  EXPECT_EQ(run("expert eval --env CartPole-v0 --model " + (dir_ / "missing.h5").string()), 2);
  write_text_atomically(dir_ / "junk.h5", "junk");
  EXPECT_EQ(run("expert eval --env CartPole-v0 --model " + (dir_ / "junk.h5").string()), 2);
  EXPECT_EQ(run("demos --env CartPole-v0 --model " + cart_model_ + " --episodes 1,x --out " +
                (dir_ / "d").string()),
            2);
  EXPECT_NE(output_.find("bad item 'x'"), std::string::npos) << output_;
  EXPECT_EQ(run("demos --env CartPole-v0 --model " + cart_model_ + " --episodes 0 --out " +
                (dir_ / "d").string()),
            2);
  EXPECT_EQ(run("demos --env CartPole-v0 --model " + cart_model_ + " --episodes 1,,2 --out " +
                (dir_ / "d").string()),
            2);
  EXPECT_EQ(run("expert train --env Nope-v0 --out " + (dir_ / "t").string()), 2);
  EXPECT_EQ(run("expert train --env CartPole-v0 --resume --out " + (dir_ / "t").string()), 2);
  EXPECT_NE(output_.find("no checkpoint"), std::string::npos) << output_;
  write_text_atomically(dir_ / "bad.toml", "gamma = 2.0\n");
  EXPECT_EQ(run("expert train --env CartPole-v0 --config " + (dir_ / "bad.toml").string() +
                " --out " + (dir_ / "t").string()),
            2);
  EXPECT_NE(output_.find("gamma"), std::string::npos) << output_;
}

TEST_F(ExpertCliTest, TrainWritesModelSummaryAndConfig) {
  write_text_atomically(dir_ / "small.toml",
                        "hidden = [16]\nlearning_starts = 100\neval_every = 0\n"
                        "checkpoint_every = 200\n");
  const std::string out = (dir_ / "expert").string();
  ASSERT_EQ(run("expert train --env CartPole-v0 --quiet --seed 4 --max-steps 500 --config " +
                (dir_ / "small.toml").string() + " --out " + out),
            0)
      << output_;
  const auto summary = nlohmann::json::parse(read_text_file(out + "/summary.json"));
  EXPECT_EQ(summary["env"], "CartPole-v0");
  EXPECT_EQ(summary["steps"], 500);
  EXPECT_EQ(summary["seed"], 4);
  EXPECT_EQ(summary["eval"]["episodes"], 100);
  EXPECT_EQ(summary["settings"]["hidden"], nlohmann::json::array({16}));
  EXPECT_FALSE(std::filesystem::exists(out + "/checkpoint.h5"));  // removed once finished
  const rl::OnlineDqnSettings s = rl::load_online_dqn_settings_toml(out + "/config.toml");
  EXPECT_EQ(s.max_steps, 500);
  EXPECT_EQ(s.target_return, 195.0);
  // The model file evaluates to the summary's numbers.
  ASSERT_EQ(run("expert eval --env CartPole-v0 --model " + out +
                "/model.h5 --episodes 100 --seed 0 --json"),
            0)
      << output_;
  const auto j = nlohmann::json::parse(output_);
  EXPECT_DOUBLE_EQ(j["mean_return"].get<double>(), summary["eval"]["mean_return"].get<double>());
}

// Box-action envs get a TRPO expert (rl/trpo_expert.h): a tiny run on Reacher-v5 writes a model
// that `expert eval`, `eval --model` and `demos --model` read, and the demonstrations are Box data.
TEST_F(ExpertCliTest, TrpoExpertForABoxEnv) {
  const std::vector<std::string> ids = env_ids();
  if (std::find(ids.begin(), ids.end(), "Reacher-v5") == ids.end())
    GTEST_SKIP() << "built without MuJoCo (BATCHIRL_WITH_MUJOCO off): no Reacher-v5";
  write_text_atomically(dir_ / "tiny.toml", "hidden = [8]\nvf_hidden = [8]\nbatch_steps = 200\n");
  const std::string out = (dir_ / "reacher").string();
  ASSERT_EQ(run("expert train --env Reacher-v5 --quiet --seed 2 --max-steps 400 --config " +
                (dir_ / "tiny.toml").string() + " --out " + out),
            0)
      << output_;
  EXPECT_NE(output_.find("Reacher-v5: TRPO, 2 iterations, 400 steps"), std::string::npos)
      << output_;
  const auto summary = nlohmann::json::parse(read_text_file(out + "/summary.json"));
  EXPECT_EQ(summary["algo"], "trpo");
  EXPECT_EQ(summary["steps"], 400);
  EXPECT_EQ(summary["training"].size(), 2u);
  EXPECT_EQ(summary["settings"]["hidden"], nlohmann::json::array({8}));
  EXPECT_EQ(summary["settings"]["gamma"], 0.99);  // the Reacher preset under the file's keys
  ASSERT_EQ(run("expert eval --env Reacher-v5 --model " + out +
                "/model.h5 --episodes 100 --seed 0 --json"),
            0)
      << output_;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(output_)["mean_return"].get<double>(),
                   summary["eval"]["mean_return"].get<double>());
  ASSERT_EQ(run("eval --env Reacher-v5 --episodes 5 --model " + out + "/model.h5"), 0) << output_;
  ASSERT_EQ(run("demos --env Reacher-v5 --model " + out + "/model.h5 --episodes 1,3 --seed 5 " +
                "--out " + (dir_ / "rd").string()),
            0)
      << output_;
  const Dataset d = load_dataset(dir_ / "rd/Reacher-v5-3.h5");
  EXPECT_TRUE(d.action_space().is_box());
  EXPECT_EQ(d.num_transitions(), 150);
  EXPECT_LE(d.continuous_actions.cwiseAbs().maxCoeff(), 1.0f);  // clipped to the env's Box
  // A TRPO expert does not fit a Discrete env, DQN cannot train a Box one; --resume is DQN's.
  EXPECT_EQ(run("expert eval --env CartPole-v0 --model " + out + "/model.h5"), 2);
  EXPECT_NE(output_.find("model has 10 inputs and actions Box(-inf, inf, (2,)) but CartPole-v0 "
                         "has 4 and Discrete(2)"),
            std::string::npos)
      << output_;
  EXPECT_EQ(run("expert train --env Reacher-v5 --algo dqn --out " + (dir_ / "x").string()), 2);
  EXPECT_NE(output_.find("Double DQN needs Discrete ones"), std::string::npos) << output_;
  EXPECT_EQ(run("expert train --env Reacher-v5 --resume --out " + (dir_ / "x").string()), 2);
  EXPECT_EQ(run("expert train --env Reacher-v5 --algo sac --out " + (dir_ / "x").string()), 2);
}

}  // namespace
}  // namespace batchirl
