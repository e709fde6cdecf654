// Kill -9 and resume (issue 13): expert training and an experiment grid, killed by SIGKILL in the
// middle of their work, finish on the next run with exactly the numbers of an uninterrupted one.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/core/dir_lock.h"
#include "batchirl/core/error.h"
#include "batchirl/core/types.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test_util::run_cli;

const fs::path kRepo = test_util::repo_root();

fs::path fresh(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / fmt::format("batchirl_kill_{}_{}", name, ::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Starts `batchirl <args>` in cwd, waits until ready() holds, then kills it with SIGKILL. Returns
// true if it was killed while still running (false: it exited first, or ready() never held
// within 120 s).
bool run_and_kill(const std::string& args, const fs::path& cwd, const fs::path& log,
                  const std::function<bool()>& ready) {
  const std::string cmd = fmt::format("cd '{}' && exec '{}' {} > '{}' 2>&1", cwd.string(),
                                      BATCHIRL_CLI, args, log.string());
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;  // finished on its own
    if (ready()) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return false;
}

json without_wall_clock(json j) {
  j.erase("wall_seconds");
  return j;
}

// Expert training killed after its first checkpoint resumes (--resume) to the same model and
// summary as a run that was never interrupted.
TEST(KillResume, ExpertTrainingKilledAfterACheckpoint) {
  const fs::path dir = fresh("expert");
  write_text_atomically(dir / "dqn.toml", "checkpoint_every = 2000\n");
  const std::string common = fmt::format(
      "expert train --env CartPole-v0 --max-steps 12000 --seed 3 "
      "--config '{}' --quiet",
      (dir / "dqn.toml").string());
  const auto whole = run_cli(fmt::format("{} --out '{}'", common, (dir / "whole").string()), dir);
  ASSERT_EQ(whole.code, 0) << whole.output;

  const fs::path killed = dir / "killed";
  fs::create_directories(killed);
  ASSERT_TRUE(run_and_kill(fmt::format("{} --out '{}'", common, killed.string()), dir,
                           dir / "kill.txt", [&] { return fs::exists(killed / "checkpoint.h5"); }))
      << read_text_file(dir / "kill.txt");
  EXPECT_FALSE(fs::exists(killed / "model.h5"));
  const auto resumed = run_cli(fmt::format("{} --out '{}' --resume", common, killed.string()), dir);
  ASSERT_EQ(resumed.code, 0) << resumed.output;

  EXPECT_EQ(without_wall_clock(json::parse(read_text_file(killed / "summary.json"))),
            without_wall_clock(json::parse(read_text_file(dir / "whole" / "summary.json"))));
  // The same network: identical Q-values on a spread of states.
  auto a = rl::QPolicy::load(killed / "model.h5");
  auto b = rl::QPolicy::load(dir / "whole" / "model.h5");
  RowMatrixF obs(64, 4);
  for (int i = 0; i < obs.rows(); ++i)
    for (int j = 0; j < 4; ++j) obs(i, j) = 0.05f * static_cast<float>((i * 7 + j * 3) % 17 - 8);
  RowMatrixF qa, qb;
  a->action_scores(obs, qa);
  b->action_scores(obs, qb);
  EXPECT_EQ(qa, qb);
  EXPECT_FALSE(fs::exists(killed / "checkpoint.h5"));  // removed once the model is written
  fs::remove_all(dir);
}

// A grid killed while cells are running (their temporary directories on disk) restarts where it
// was: the leftovers are removed, finished cells are kept, and the summary is the one an
// uninterrupted run writes.
TEST(KillResume, GridKilledMidCell) {
  const fs::path dir = fresh("grid");
  const fs::path whole = dir / "whole", killed = dir / "killed";
  const auto a = test_util::run_cli_from(
      kRepo,
      fmt::format("experiment experiments/smoke.toml --out '{}' --jobs 2 --quiet", whole.string()),
      dir);
  ASSERT_EQ(a.code, 0) << a.output;

  auto mid_cell = [&] {
    bool partial = false, finished = false;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(killed, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      const std::string name = it->path().filename().string();
      partial |= name.find(".partial.") != std::string::npos;
      finished |= name == "eval.json";
    }
    return partial && finished;
  };
  ASSERT_TRUE(run_and_kill(fmt::format("experiment experiments/smoke.toml --out '{}' --jobs 2 "
                                       "--quiet",
                                       killed.string()),
                           kRepo, dir / "kill.txt", mid_cell))
      << read_text_file(dir / "kill.txt");
  EXPECT_FALSE(fs::exists(killed / "summary.csv"));
  // Its --jobs workers die with it (PR_SET_PDEATHSIG): the lock they inherited is soon free.
  bool free = false;
  for (int i = 0; i < 500 && !free; ++i) {
    try {
      DirLock probe(killed, "test");
      free = true;
    } catch (const Error&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ASSERT_TRUE(free) << "the killed grid's workers still hold its lock after 5 s";
  const auto b = test_util::run_cli_from(
      kRepo,
      fmt::format("experiment experiments/smoke.toml --out '{}' --jobs 2 --quiet", killed.string()),
      dir);
  ASSERT_EQ(b.code, 0) << b.output;
  EXPECT_EQ(b.output.find(" 0 done before"), std::string::npos) << b.output;  // kept some
  EXPECT_EQ(read_text_file(killed / "summary.csv"), read_text_file(whole / "summary.csv"));
  for (const auto& e : fs::recursive_directory_iterator(killed))
    EXPECT_EQ(e.path().filename().string().find(".partial."), std::string::npos) << e.path();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
