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
#include "batchirl/data/dataset.h"
#include "batchirl/data/io.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/dqn_settings.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl {
namespace {

// sub holds the steps t = 0, k, 2k, ... of each episode of whole, each with its own fields.
void testing_expect_subsampled(const Dataset& whole, const Dataset& sub, int k) {
  ASSERT_EQ(sub.num_episodes(), whole.num_episodes());
  for (int e = 0; e < whole.num_episodes(); ++e) {
    const int64_t len = whole.episode_length(e);
    ASSERT_EQ(sub.episode_length(e), (len + k - 1) / k) << e;
    for (int64_t j = 0; j < sub.episode_length(e); ++j) {
      const int64_t i = whole.episode_begin(e) + j * k, r = sub.episode_begin(e) + j;
      EXPECT_EQ(sub.time_index[r], j * k);
      EXPECT_EQ(sub.observations.row(r), whole.observations.row(i));
      EXPECT_EQ(sub.next_observations.row(r), whole.next_observations.row(i));
      EXPECT_EQ(sub.actions[r], whole.actions[i]);
      EXPECT_EQ(sub.rewards[r], whole.rewards[i]);
    }
    const int64_t last = sub.episode_end(e) - 1, wlast = whole.episode_end(e) - 1;
    const bool kept_last = (len - 1) % k == 0;
    EXPECT_EQ(sub.terminated[last], kept_last ? whole.terminated[wlast] : 0) << e;
    EXPECT_EQ(sub.truncated[last], kept_last ? whole.truncated[wlast] : 1) << e;
  }
}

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

// The committed CartPole-v1 expert plays at the episode cap (500), the level the strict-batch
// protocol's experts play at, on starts it was never evaluated on, and its config.toml says so.
TEST_F(ExpertCliTest, CommittedCartPoleV1ExpertPlaysAtTheCap) {
  const std::string dir = std::string(BATCHIRL_TEST_DATA) + "/../../models/experts/CartPole-v1";
  ASSERT_EQ(run("expert eval --env CartPole-v1 --model " + dir +
                "/model.h5 --episodes 20 --seed 7000 --json"),
            0)
      << output_;
  const auto j = nlohmann::json::parse(output_);
  EXPECT_EQ(j["mean_return"].get<double>(), 500.0);
  EXPECT_EQ(j["std_return"].get<double>(), 0.0);
  EXPECT_EQ(rl::load_online_dqn_settings_toml(dir + "/config.toml").target_return, 500.0);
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

TEST_F(ExpertCliTest, SoftmaxDemosAreReproducibleAndNotGreedy) {
  const std::string base = "demos --env CartPole-v0 --model " + cart_model_ + " --episodes 2,5 ";
  ASSERT_EQ(run(base + "--seed 3 --out " + (dir_ / "g").string()), 0) << output_;
  ASSERT_EQ(run(base + "--seed 3 --policy softmax --tau 0.5 --out " + (dir_ / "a").string()), 0)
      << output_;
  ASSERT_EQ(run(base + "--seed 3 --policy softmax --tau 0.5 --out " + (dir_ / "b").string()), 0)
      << output_;
  // Same seed: the same file, byte for byte.
  EXPECT_EQ(read_text_file(dir_ / "a" / "CartPole-v0-5.h5"),
            read_text_file(dir_ / "b" / "CartPole-v0-5.h5"));
  const Dataset greedy = load_dataset(dir_ / "g" / "CartPole-v0-5.h5");
  const Dataset soft = load_dataset(dir_ / "a" / "CartPole-v0-5.h5");
  // Same start states (reset(3 + k)), other actions.
  for (int e = 0; e < 5; ++e)
    EXPECT_EQ(soft.observations.row(soft.episode_begin(e)),
              greedy.observations.row(greedy.episode_begin(e)));
  EXPECT_NE(soft.actions, greedy.actions);
  // The untrained network's Q-values differ little: at τ = 0.5 both actions are drawn.
  int ones = 0;
  for (int32_t a : soft.actions) ones += a;
  EXPECT_GT(ones, 0);
  EXPECT_LT(ones, static_cast<int>(soft.actions.size()));
  // Another seed: other draws.
  ASSERT_EQ(run(base + "--seed 4 --policy softmax --tau 0.5 --out " + (dir_ / "c").string()), 0);
  EXPECT_NE(read_text_file(dir_ / "a" / "CartPole-v0-5.h5"),
            read_text_file(dir_ / "c" / "CartPole-v0-5.h5"));
  // demos.json records what was used.
  const auto rec = nlohmann::json::parse(read_text_file(dir_ / "a" / "demos.json"));
  EXPECT_EQ(rec["policy"], "softmax");
  EXPECT_DOUBLE_EQ(rec["tau"].get<double>(), 0.5);
  EXPECT_EQ(rec["seed"], 3);
  EXPECT_EQ(rec["reset_seeds"], nlohmann::json::array({3, 4, 5, 6, 7}));
  EXPECT_EQ(rec["subsample"], 1);
  EXPECT_TRUE(rec["min_return"].is_null());
  EXPECT_EQ(rec["files"][1]["transitions"], soft.num_transitions());
  // A tiny τ is the greedy expert again.
  ASSERT_EQ(run(base + "--seed 3 --policy softmax --tau 1e-9 --out " + (dir_ / "t").string()), 0);
  EXPECT_EQ(load_dataset(dir_ / "t" / "CartPole-v0-5.h5").actions, greedy.actions);
}

TEST_F(ExpertCliTest, MinReturnKeepsOnlyEpisodesAtTheLevel) {
  const std::string base = "demos --env CartPole-v0 --model " + cart_model_ +
                           " --policy softmax --tau 1 --episodes 3 --seed 20 ";
  ASSERT_EQ(run(base + "--out " + (dir_ / "all").string()), 0) << output_;
  ASSERT_EQ(run(base + "--min-return 25 --out " + (dir_ / "f").string()), 0) << output_;
  const Dataset f = load_dataset(dir_ / "f" / "CartPole-v0-3.h5");
  ASSERT_EQ(f.num_episodes(), 3);
  for (double r : f.episode_returns()) EXPECT_GE(r, 25.0);
  const auto rec = nlohmann::json::parse(read_text_file(dir_ / "f" / "demos.json"));
  EXPECT_DOUBLE_EQ(rec["min_return"].get<double>(), 25.0);
  EXPECT_GT(rec["episodes_run"].get<int>(), 3);  // some episodes fell short (~22 on average)
  // The kept episodes start where their recorded reset seeds say.
  auto env = make_env("CartPole-v0");
  for (int k = 0; k < 3; ++k) {
    env->reset(rec["reset_seeds"][k].get<uint64_t>());
    for (int i = 0; i < 4; ++i)
      EXPECT_EQ(f.observations(f.episode_begin(k), i), env->observation()[i]);
  }
  // Impossible (CartPole-v0 stops at 200): after 20 x 3 episodes, an error saying how many.
  EXPECT_EQ(run(base + "--min-return 500 --out " + (dir_ / "x").string()), 2);
  EXPECT_NE(output_.find("demos: --min-return 500: only 0 of 60 episodes (reset seeds 20..79) had "
                         "a return >= 500; 3 were requested"),
            std::string::npos)
      << output_;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "x"));
}

TEST_F(ExpertCliTest, SubsampledDemosKeepEveryKthStepWithItsTime) {
  const std::string base = "demos --env CartPole-v0 --model " + cart_model_ +
                           " --policy softmax --tau 1 --episodes 4 --seed 8 ";
  ASSERT_EQ(run(base + "--out " + (dir_ / "w").string()), 0) << output_;
  ASSERT_EQ(run(base + "--subsample 4 --out " + (dir_ / "s").string()), 0) << output_;
  const Dataset whole = load_dataset(dir_ / "w" / "CartPole-v0-4.h5");
  const Dataset sub = load_dataset(dir_ / "s" / "CartPole-v0-4.h5");
  testing_expect_subsampled(whole, sub, 4);
  EXPECT_NE(output_.find("every 4-th of " + std::to_string(whole.num_transitions()) + " steps"),
            std::string::npos)
      << output_;
  // data convert --subsample gives the same file from the whole recording, and CSV keeps t.
  ASSERT_EQ(run("data convert " + (dir_ / "w" / "CartPole-v0-4.h5").string() + " " +
                (dir_ / "c.h5").string() + " --subsample 4"),
            0)
      << output_;
  EXPECT_EQ(read_text_file(dir_ / "c.h5"), read_text_file(dir_ / "s" / "CartPole-v0-4.h5"));
  ASSERT_EQ(run("data convert " + (dir_ / "c.h5").string() + " " + (dir_ / "c.csv").string()), 0);
  EXPECT_EQ(load_dataset(dir_ / "c.csv").time_index, sub.time_index);
  EXPECT_EQ(run("data convert " + (dir_ / "c.h5").string() + " " + (dir_ / "m").string()), 2);
  EXPECT_NE(output_.find("Minari stores whole episodes"), std::string::npos) << output_;
  EXPECT_EQ(run("data convert " + (dir_ / "c.h5").string() + " " + (dir_ / "d.h5").string() +
                " --subsample 0"),
            2);
  EXPECT_NE(output_.find("--subsample must be >= 1, got 0"), std::string::npos) << output_;
  // --subsample-offset O: t = O, O + K, ... from demos and from data convert, the same bytes, and
  // the offset recorded; out of [0, K) is a one-line error.
  ASSERT_EQ(run(base + "--subsample 4 --subsample-offset 3 --out " + (dir_ / "o").string()), 0)
      << output_;
  const Dataset off = load_dataset(dir_ / "o" / "CartPole-v0-4.h5");
  EXPECT_EQ(off.time_index, subsample_episodes(whole, 4, 3).time_index);
  EXPECT_EQ(off.time_index.front(), 3);
  EXPECT_EQ(nlohmann::json::parse(read_text_file(dir_ / "o" / "demos.json"))["subsample_offset"],
            3);
  ASSERT_EQ(run("data convert " + (dir_ / "w" / "CartPole-v0-4.h5").string() + " " +
                (dir_ / "co.h5").string() + " --subsample 4 --subsample-offset 3"),
            0)
      << output_;
  EXPECT_EQ(read_text_file(dir_ / "co.h5"), read_text_file(dir_ / "o" / "CartPole-v0-4.h5"));
  EXPECT_EQ(run("data convert " + (dir_ / "c.h5").string() + " " + (dir_ / "d.h5").string() +
                " --subsample 4 --subsample-offset 4"),
            2);
  EXPECT_NE(output_.find("--subsample-offset must be in [0, --subsample = 4), got 4"),
            std::string::npos)
      << output_;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "d.h5"));
}

// --no-next-obs: (s, a)-only files, from demos or from data convert, and the same bytes either way;
// bc runs on one, tril refuses it, Minari cannot hold it.
TEST_F(ExpertCliTest, NoNextObsWritesSaOnlyDatasets) {
  const std::string base = "demos --env CartPole-v0 --model " + cart_model_ +
                           " --policy softmax --tau 1 --episodes 3 --seed 8 --subsample 5 ";
  ASSERT_EQ(run(base + "--out " + (dir_ / "w").string()), 0) << output_;
  ASSERT_EQ(run(base + "--no-next-obs --out " + (dir_ / "s").string()), 0) << output_;
  const Dataset with = load_dataset(dir_ / "w" / "CartPole-v0-3.h5");
  const Dataset sa = load_dataset(dir_ / "s" / "CartPole-v0-3.h5");
  EXPECT_TRUE(with.has_next_observations());
  EXPECT_FALSE(sa.has_next_observations());
  EXPECT_TRUE(sa.observations == with.observations);
  EXPECT_EQ(sa.actions, with.actions);
  EXPECT_EQ(sa.time_index, with.time_index);
  EXPECT_EQ(nlohmann::json::parse(read_text_file(dir_ / "s" / "demos.json"))["next_observations"],
            false);
  ASSERT_EQ(run("data convert " + (dir_ / "w" / "CartPole-v0-3.h5").string() + " " +
                (dir_ / "c.h5").string() + " --no-next-obs"),
            0)
      << output_;
  EXPECT_EQ(read_text_file(dir_ / "c.h5"), read_text_file(dir_ / "s" / "CartPole-v0-3.h5"));
  ASSERT_EQ(run("data convert " + (dir_ / "c.h5").string() + " " + (dir_ / "c.csv").string()), 0);
  EXPECT_FALSE(load_dataset(dir_ / "c.csv").has_next_observations());
  ASSERT_EQ(run("data info " + (dir_ / "c.csv").string()), 0);
  EXPECT_NE(output_.find("next obs.:     none ((s, a) only"), std::string::npos) << output_;
  ASSERT_EQ(run("data info --json " + (dir_ / "c.csv").string()), 0);
  EXPECT_NE(output_.find("\"next_observations\":false"), std::string::npos) << output_;
  EXPECT_EQ(run("data convert " + (dir_ / "w" / "CartPole-v0-3.h5").string() + " " +
                (dir_ / "m").string() + " --no-next-obs"),
            2);
  EXPECT_NE(output_.find("the dataset has no next observations"), std::string::npos) << output_;
  const std::string sa_file = (dir_ / "c.h5").string();
  EXPECT_EQ(run("irl --method tril --data " + sa_file + " --out " + (dir_ / "t").string()), 2);
  EXPECT_NE(output_.find("method tril needs next observations (s'), the dataset has none"),
            std::string::npos)
      << output_;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "t" / "config.toml"));
}

TEST_F(ExpertCliTest, BadDemosOptionsAreOneLineErrors) {
  const std::string base = "demos --env CartPole-v0 --episodes 2 --out " + (dir_ / "o").string();
  struct Case {
    std::string args, needle;
  };
  const std::vector<Case> cases = {
      {" --model " + cart_model_ + " --policy softmax", "--policy softmax needs --tau"},
      {" --model " + cart_model_ + " --policy softmax --tau 0",
       "--tau must be finite and > 0, got 0"},
      {" --model " + cart_model_ + " --policy softmax --tau -2", "--tau must be finite and > 0"},
      {" --model " + cart_model_ + " --policy softmax --tau inf", "--tau must be finite and > 0"},
      {" --model " + cart_model_ + " --policy softmax --tau nan", "--tau must be finite and > 0"},
      {" --model " + cart_model_ + " --tau 1", "--tau is the temperature of --policy softmax"},
      {" --policy softmax --tau 1", "--policy softmax samples from the Q-network of --model"},
      {" --model " + cart_model_ + " --subsample 0", "--subsample must be >= 1, got 0"},
      {" --model " + cart_model_ + " --subsample-offset 1",
       "--subsample-offset must be in [0, --subsample = 1), got 1"},
      {" --model " + cart_model_ + " --subsample 5 --subsample-offset -1",
       "--subsample-offset must be in [0, --subsample = 5), got -1"},
      {" --model " + cart_model_ + " --min-return nan", "--min-return must be finite"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(run(base + c.args), 2) << c.args << ": " << output_;
    EXPECT_NE(output_.find(c.needle), std::string::npos) << c.args << ": " << output_;
    EXPECT_EQ(std::count(output_.begin(), output_.end(), '\n'), 1) << output_;
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "o"));  // nothing written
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
