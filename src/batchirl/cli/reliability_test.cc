// Hostile inputs (issue 13): each test crafts a small bad file (or uses one under
// tests/data/hostile) and checks the one-line Error / exit code 2, or that nothing was damaged.
#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/core/dir_lock.h"
#include "batchirl/core/error.h"
#include "batchirl/core/limits.h"
#include "batchirl/data/csv_io.h"
#include "batchirl/data/d4rl_io.h"
#include "batchirl/data/io.h"
#include "batchirl/data/minari_io.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/run_settings.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/rl/dqn_settings.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test_util::run_cli;

const fs::path kRepo = fs::path(BATCHIRL_TEST_DATA).parent_path().parent_path();
const fs::path kHostile = fs::path(BATCHIRL_TEST_DATA) / "hostile";

fs::path fresh(const std::string& name) {
  fs::path d = fs::temp_directory_path() / fmt::format("batchirl_rel_{}_{}", name, ::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The message of the Error f throws ("" if none; other exceptions fail the test).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string bytes_of(const fs::path& p) { return read_text_file(p); }

nn::Network<float> small_network(int hidden = 16) {
  nn::Architecture arch;
  arch.input_dim = 4;
  arch.parts = {nn::mlp_part("q", {hidden}, 2)};
  return nn::Network<float>(arch, uint64_t{1});
}

void save_with_metadata(const fs::path& path, const json& meta) {
  nn::ModelExtras extras;
  extras.metadata = meta.dump();
  nn::save_model(path, small_network(), extras);
}

// Replaces a root string attribute of an HDF5 file.
void set_root_string_attr(const fs::path& path, const std::string& name, const std::string& value) {
  H5::H5File f(path.string(), H5F_ACC_RDWR);
  if (f.attrExists(name)) f.removeAttr(name);
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  H5::Attribute a = f.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, value);
}

Dataset demos() { return test_util::lean_demos(2); }

// --- Crash ---------------------------------------------------------------------------------------

TEST(Hostile, BehaviourModelCyclesAreErrorsNotStackOverflows) {
  const fs::path dir = fresh("cycle");
  save_with_metadata(dir / "self.h5",
                     {{"kind", "dqn"}, {"behavior", "self.h5"}, {"bcq_threshold", 0.3}});
  save_with_metadata(dir / "a.h5", {{"kind", "dqn"}, {"behavior", "b.h5"}, {"bcq_threshold", 0.3}});
  save_with_metadata(dir / "b.h5",
                     {{"kind", "dqn"}, {"behavior", "./a.h5"}, {"bcq_threshold", 0.3}});
  EXPECT_NE(error_of([&] { load_policy_file(dir / "self.h5"); }).find("already in its own chain"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load_policy_file(dir / "a.h5"); }).find("already in its own chain"),
            std::string::npos);
  const auto r = run_cli(
      fmt::format("eval --env CartPole-v0 --model '{}' --episodes 1", (dir / "self.h5").string()),
      dir);
  EXPECT_EQ(r.code, 2) << r.output;
  fs::remove_all(dir);
}

// --- Damage --------------------------------------------------------------------------------------

TEST(Hostile, LateCheckedSettingsLeaveAFinishedRunUntouched) {
  const fs::path dir = fresh("damage");
  save_dataset(dir / "d.h5", demos());
  const fs::path run = dir / "run";
  const auto first = run_cli(fmt::format("irl --data '{}' --method random --out '{}' --quiet",
                                         (dir / "d.h5").string(), run.string()),
                             dir);
  ASSERT_EQ(first.code, 0) << first.output;
  std::map<std::string, std::string> before;
  for (const auto& e : fs::recursive_directory_iterator(run))
    if (e.is_regular_file()) before[e.path().string()] = bytes_of(e.path());
  const std::vector<std::string> configs = {
      "[al]\nmax_iterations = -1\n",
      "[dsfn]\nhidden = [-64, 64]\n",
      "[dsfn]\ngamma = 2.0\n[dqn]\ngamma = 2.0\n[baseline.lstd]\ngamma = 2.0\n",
      "[dsfn]\nhidden = [70000, 70000]\neval_every = 0\n",
  };
  for (const std::string& text : configs) {
    write_text_atomically(dir / "bad.toml", text);
    const auto r =
        run_cli(fmt::format("irl --data '{}' --method random --out '{}' --config '{}'",
                            (dir / "d.h5").string(), run.string(), (dir / "bad.toml").string()),
                dir);
    EXPECT_EQ(r.code, 2) << text << r.output;
    EXPECT_NE(r.output.find("batchirl: error: "), std::string::npos) << r.output;
    std::map<std::string, std::string> after;
    for (const auto& e : fs::recursive_directory_iterator(run))
      if (e.is_regular_file()) after[e.path().string()] = bytes_of(e.path());
    EXPECT_TRUE(after == before) << "run directory changed for: " << text;
  }
  // A bad DSFN setting is refused before anything is written even for a method without DSFN.
  IrlConfig c;
  c.method = "random";
  c.dsfn.hidden = {0};
  c.quiet = true;
  const fs::path fresh_run = dir / "never";
  EXPECT_NE(error_of([&] { run_irl(demos(), "lean", c, fresh_run); }).find("dsfn.hidden"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(fresh_run));
  fs::remove_all(dir);
}

// --- Locks ---------------------------------------------------------------------------------------

TEST(Hostile, ASecondProcessOnOneOutDirectoryIsRefused) {
  const fs::path dir = fresh("lock");
  save_dataset(dir / "d.h5", demos());
  const fs::path run = dir / "run";
  {
    const DirLock held(run, "irl --out");
    EXPECT_EQ(read_text_file(run / DirLock::kFileName), fmt::format("{}\n", ::getpid()));
    // Another holder, even in this process, is refused (flock is per open file).
    EXPECT_NE(error_of([&] {
                DirLock again(run, "irl --out");
              }).find("locked by another batchirl process"),
              std::string::npos);
    const auto r = run_cli(fmt::format("irl --data '{}' --method random --out '{}' --quiet",
                                       (dir / "d.h5").string(), run.string()),
                           dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(fmt::format("irl --out: locked by another batchirl process (pid {})",
                                        ::getpid())),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(run / "result.json"));
    // The grid command takes the same lock on its --out (run from the repository, where the
    // smoke grid's experts are).
    const int status = std::system(
        fmt::format(
            "cd '{}' && '{}' experiment experiments/smoke.toml --out '{}' --quiet > '{}' 2>&1",
            kRepo.string(), BATCHIRL_CLI, run.string(), (dir / "grid.txt").string())
            .c_str());
    const std::string g = read_text_file(dir / "grid.txt");
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << g;
    EXPECT_NE(g.find("experiment --out: locked by another batchirl process"), std::string::npos)
        << g;
  }
  EXPECT_FALSE(fs::exists(run / DirLock::kFileName));  // released and removed
  // A stale lock (its owner killed: the file stays, the flock went with the process) is taken
  // over, and the run succeeds.
  write_text_atomically(run / DirLock::kFileName, "999999999\n");
  const auto r = run_cli(fmt::format("irl --data '{}' --method random --out '{}' --quiet",
                                     (dir / "d.h5").string(), run.string()),
                         dir);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(run / "result.json"));
  EXPECT_FALSE(fs::exists(run / DirLock::kFileName));
  fs::remove_all(dir);
}

// --- Exit 3 where the input is at fault; hangs; resource limits ----------------------------------

// --- Accepted silently ---------------------------------------------------------------------------

// --- Wrong class of error ------------------------------------------------------------------------

// --- Silent corruption ---------------------------------------------------------------------------

// Flips one byte in the middle of the first occurrence of `needle` in the file.
void flip_inside(const fs::path& path, const std::string& needle) {
  std::string bytes = bytes_of(path);
  const std::size_t at = bytes.find(needle);
  ASSERT_NE(at, std::string::npos);
  bytes[at + needle.size() / 2] ^= 0x5a;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// --- Reproducible bytes --------------------------------------------------------------------------

}  // namespace
}  // namespace batchirl
