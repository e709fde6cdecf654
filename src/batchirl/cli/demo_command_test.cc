// `batchirl demo` (the main job) through the real binary, on a small configuration (the default
// one is what scripts/main runs).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/env/env.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;

TEST(DemoCliTest, RunsSmallConfigurationAndRejectsMissingExpert) {
  const fs::path dir =
      fs::temp_directory_path() / ("batchirl_demo_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_text_atomically(dir / "small.toml",
                        "quiet = true\n[tril]\nmax_iterations = 500\n[dsfn]\nmax_iterations = "
                        "500\n[dqn]\nmax_iterations = 300\n[al]\nmax_iterations = 1\n");
  const std::string expert =
      std::string(BATCHIRL_TEST_DATA) + "/../../models/experts/CartPole-v0/model.h5";
  test_util::CliRun r = test_util::run_cli(
      "demo --episodes 3 --eval-episodes 5 --transfer-steps 600 --expert " + expert + " --config " +
          (dir / "small.toml").string() + " --out " + (dir / "demo").string(),
      dir);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "demo" / "tril+dsfn" / "result.json"));
  EXPECT_TRUE(fs::exists(dir / "demo" / "results.csv"));
  // Rows expert, random, then the methods; the expert normalises to 1 and random to 0.
  const auto results = nlohmann::json::parse(read_text_file(dir / "demo" / "results.json"));
  // expert, random, bc, tril, tril+dsfn, lstd-mu, scirl, then the random-w and zero controls.
  ASSERT_EQ(results["results"].size(), 9u);
  EXPECT_EQ(results["results"][0]["method"], "expert");
  EXPECT_EQ(results["results"][0]["normalized_return"], 1.0);
  EXPECT_EQ(results["results"][1]["method"], "random");
  EXPECT_EQ(results["results"][1]["normalized_return"], 0.0);
  // Reward-learning methods carry a transfer figure; imitation-only ones do not.
  EXPECT_TRUE(results["results"][2]["transfer_normalized_return"].is_null());    // bc
  EXPECT_TRUE(results["results"][4]["transfer_normalized_return"].is_number());  // tril+dsfn
  EXPECT_TRUE(results["results"][6]["transfer_normalized_return"].is_number());  // scirl
  EXPECT_EQ(results["results"][7]["method"], "random-w");
  EXPECT_TRUE(results["results"][8]["transfer_normalized_return"].is_number());
  EXPECT_EQ(
      test_util::run_cli("demo --expert missing.h5 --out " + (dir / "demo2").string(), dir).code,
      2);
  // A Box env is refused before anything is recorded (where it is built).
  const std::vector<std::string> ids = env_ids();
  if (std::find(ids.begin(), ids.end(), "Reacher-v5") != ids.end()) {
    r = test_util::run_cli("demo --env Reacher-v5 --out " + (dir / "demo3").string(), dir);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("the batch methods need Discrete ones"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "demo3"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
