// `batchirl gmmil` through the real binary: a tiny run whose policy `eval --model` reads, and
// one-line errors with exit code 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/data/io.h"
#include "batchirl/data/test_util.h"
#include "batchirl/il/hypercube.h"

namespace batchirl {
namespace {

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST(GmmilCli, TinyRunWritesAPolicyThatEvalReads) {
  batchirl::testing::TempDir dir;
  // Demonstrations by `demos --policy expert` (the hand-crafted expert on the state).
  test_util::CliRun d = test_util::run_cli(
      "demos --env HypercubeNav-d5-v0 --policy expert --episodes 5 --out " + dir.path().string(),
      dir.path());
  ASSERT_EQ(d.code, 0) << d.output;
  std::filesystem::rename(dir / "HypercubeNav-d5-v0-5.h5", dir / "demos.h5");
  EXPECT_EQ(load_dataset(dir / "demos.h5").actions,
            il::hypercube_expert_demos("HypercubeNav-d5-v0", 5, 0).actions);
  write_text_atomically(dir / "tiny.toml",
                        "eval_episodes = 5\n[trpo]\nbatch_steps = 300\nhidden = [16]\n"
                        "vf_hidden = [16]\n[mmd]\ndata_subsample = 2\n");
  const std::string base = "gmmil --env HypercubeNav-d5-v0 --data " + (dir / "demos.h5").string();
  test_util::CliRun r =
      test_util::run_cli(base + " --iterations 2 --seed 3 --quiet --config " +
                             (dir / "tiny.toml").string() + " --out " + (dir / "run").string(),
                         dir.path());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("gmmil on HypercubeNav-d5-v0: 2 iterations"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("time to goal"), std::string::npos) << r.output;
  for (const char* f : {"config.toml", "log.txt", "result.json", "policies/gmmil.h5"})
    EXPECT_TRUE(std::filesystem::exists(dir / "run" / f)) << f;
  r = test_util::run_cli("eval --env HypercubeNav-d5-v0 --episodes 5 --model " +
                             (dir / "run/policies/gmmil.h5").string(),
                         dir.path());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("HypercubeNav-d5-v0: 5 episodes from seed 0: return"), std::string::npos)
      << r.output;

  // eval --run reads the run directory too (its policy, the TRPO discount; no held-out demos).
  r = test_util::run_cli(
      "eval --env HypercubeNav-d5-v0 --episodes 5 --run " + (dir / "run").string(), dir.path());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("discounted return (gamma 0.995)"), std::string::npos) << r.output;

  // --resume continues from the checkpoint (the tiny run wrote one after its last iteration).
  r = test_util::run_cli(base + " --iterations 3 --seed 3 --quiet --resume --config " +
                             (dir / "tiny.toml").string() + " --out " + (dir / "run").string(),
                         dir.path());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(read_text_file(dir / "run/log.txt").find("resume: continuing after iteration 1"),
            std::string::npos);

  // Errors: one line, exit 2.
  r = test_util::run_cli("gmmil --env Nope-v0 --data " + (dir / "demos.h5").string() + " --out " +
                             (dir / "x").string(),
                         dir.path());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("unknown environment id 'Nope-v0'"), std::string::npos) << r.output;
  r = test_util::run_cli("gmmil --env HypercubeNav-d50-v0 --data " + (dir / "demos.h5").string() +
                             " --out " + (dir / "x").string(),
                         dir.path());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("observations have 5 dimensions, HypercubeNav-d50-v0 has 50"),
            std::string::npos)
      << r.output;
  write_text_atomically(dir / "bad.toml", "[mmd]\nbandwidth_refrsh = 3\n");
  r = test_util::run_cli(
      base + " --config " + (dir / "bad.toml").string() + " --out " + (dir / "x").string(),
      dir.path());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("unknown key 'bandwidth_refrsh'"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
}

}  // namespace
}  // namespace batchirl
