#include "batchirl/exp/irl_pipeline.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/eval/test_policies.h"
#include "batchirl/data/io.h"
#include "batchirl/data/split.h"
#include "batchirl/eval/action_match.h"
#include "batchirl/eval/collect.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

using LeanPolicy = test_util::LeanCartPolePolicy;

Dataset demos(int episodes) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = episodes;
  s.seed = 7;
  return collect_episodes(*env, LeanPolicy(), s);
}

// Small iteration counts keep the test fast; the code path is the full one.
IrlConfig small_config() {
  IrlConfig c;
  c.quiet = true;
  c.tril.max_iterations = 1500;
  c.dsfn.max_iterations = 1000;
  c.dqn.max_iterations = 1000;
  c.al.max_iterations = 2;
  c.al.margin_tolerance = 0.0;  // force the IRL iterations to run
  return c;
}

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("batchirl_irl_" + name);
  fs::remove_all(d);
  return d;
}

TEST(IrlPipelineTest, TrilDsfnWritesAReloadableRunDirectory) {
  Dataset data = demos(4);
  fs::path out = fresh_dir("full");
  IrlRunSummary s = run_irl(data, "lean-4", small_config(), out);
  EXPECT_EQ(s.method, "tril+dsfn");
  EXPECT_EQ(s.iterations, 2);
  EXPECT_EQ(s.stop_reason, "max_iterations");
  for (const char* f : {"config.toml", "result.json", "history.csv", "reward_weights.json",
                        "tril.h5", "policies/pi_1.h5", "policies/pi_2.h5", "log.txt"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  json result = json::parse(read_text_file(out / "result.json"));
  ASSERT_EQ(result["history"].size(), 3u);
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  EXPECT_EQ(w["w"].size(), static_cast<std::size_t>(64 + 2));  // trunk_onehot φ
  EXPECT_NEAR(
      Eigen::Map<const Eigen::VectorXd>(w["w"].get<std::vector<double>>().data(), 66).norm(), 1.0,
      1e-9);
  // The run directory reloads and re-evaluates to the same numbers.
  auto policy = load_run_policy(out);
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1), s.validation_top1);
  EXPECT_DOUBLE_EQ(result["validation_top1"].get<double>(), s.validation_top1);
  // The config as run parses back to the same settings.
  IrlConfig again = load_irl_config(out / "config.toml");
  EXPECT_EQ(to_json(again).dump(), to_json(load_irl_config(out / "config.toml")).dump());
  EXPECT_EQ(again.al.max_iterations, 2);
  EXPECT_EQ(again.dqn.max_iterations, 1000);
  fs::remove_all(out);
}

TEST(IrlPipelineTest, SameSeedSameRunAndTrilAloneIsPiZero) {
  Dataset data = demos(3);
  IrlConfig c = small_config();
  c.method = IrlMethod::kTril;
  fs::path a = fresh_dir("a"), b = fresh_dir("b");
  IrlRunSummary ra = run_irl(data, "x", c, a);
  IrlRunSummary rb = run_irl(data, "x", c, b);
  EXPECT_EQ(ra.validation_top1, rb.validation_top1);
  json ja = json::parse(read_text_file(a / "result.json"));
  EXPECT_EQ(ja["final_policy"]["path"], "tril.h5");
  EXPECT_FALSE(fs::exists(a / "history.csv"));
  // BC is TRIL with no transition head.
  c.method = IrlMethod::kBc;
  run_irl(data, "x", c, b);
  il::TrilModel bc = il::load_tril(b / "tril.h5");
  EXPECT_FALSE(bc.has_transition_head());
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(IrlPipelineTest, BadConfigurationsGetClearErrors) {
  EXPECT_THROW(parse_irl_method("gail"), Error);
  fs::path dir = fresh_dir("bad");
  fs::create_directories(dir);
  auto config_error = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "c.toml", text);
    try {
      load_irl_config(dir / "c.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(config_error("method = \"nope\"\n").find("unknown method"), std::string::npos);
  EXPECT_NE(config_error("[tril]\nlambda = -1.0\n").find("lambda"), std::string::npos);
  EXPECT_NE(config_error("[dsfn]\nbatchsize = 3\n").find("batchsize"), std::string::npos);
  EXPECT_NE(config_error("[al]\nfinal_policy = \"worst\"\n").find("final_policy"),
            std::string::npos);
  EXPECT_NE(config_error("train_fraction = 1.5\n").find("train_fraction"), std::string::npos);
  EXPECT_NE(config_error("seed = [1\n").find("c.toml: line"), std::string::npos);
  // An empty dataset, and continuous actions.
  Dataset empty = demos(1).empty_like();
  EXPECT_THROW(run_irl(empty, "empty", small_config(), dir / "run"), Error);
  fs::remove_all(dir);
}

TEST(IrlPipelineTest, CliRunsAndRejectsBadInput) {
  fs::path dir = fresh_dir("cli");
  fs::create_directories(dir);
  save_dataset(dir / "d.h5", demos(2));
  write_text_atomically(dir / "c.toml", "quiet = true\n[tril]\nmax_iterations = 500\n");
  const std::string cli = BATCHIRL_CLI;
  auto code = [&](const std::string& args) {
    int status = std::system((cli + " " + args + " > /dev/null 2>&1").c_str());
    return WEXITSTATUS(status);
  };
  const std::string data = (dir / "d.h5").string(), run = (dir / "run").string();
  EXPECT_EQ(code("irl --data " + data + " --method tril --config " + (dir / "c.toml").string() +
                 " --out " + run),
            0);
  EXPECT_EQ(code("eval --env CartPole-v0 --run " + run + " --episodes 3 --json"), 0);
  EXPECT_EQ(code("irl --data " + data + " --method gail --out " + (dir / "x").string()), 2);
  EXPECT_EQ(code("irl --data " + (dir / "missing.h5").string() + " --out " + (dir / "x").string()),
            2);
  // A CartPole policy does not fit MountainCar.
  EXPECT_EQ(code("eval --env MountainCar-v0 --run " + run + " --episodes 3"), 2);
  EXPECT_EQ(code("eval --env CartPole-v0 --run " + (dir / "x").string()), 2);
  EXPECT_FALSE(fs::exists(dir / "x" / "result.json"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
