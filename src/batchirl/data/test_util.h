// Helpers shared by the data layer's tests (header-only; not part of the library): temporary
// directories, toy datasets, the CartPole reference rows, and running the CLI or python.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/data/dataset.h"

namespace batchirl::testing {

namespace fs = std::filesystem;

// The message of the batchirl Error that f throws, or "" when it throws none.
template <typename F>
std::string error_from(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ =
        fs::temp_directory_path() / ("batchirl_" + std::string(info ? info->name() : "t") + "_" +
                                     std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

inline void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A small dataset exercising every flag combination. Within an episode s'_t == s_{t+1}, so it
// can be written as Minari too. Rewards are not all float32-exact (0.1 * k).
inline Dataset toy_dataset(ActionKind kind, int episodes = 4, int obs_dim = 3, int act_dim = 2) {
  Dataset ds;
  ds.env_id = "Toy-v0";
  ds.action_kind = kind;
  ds.num_actions = kind == ActionKind::kDiscrete ? 3 : 0;
  for (int e = 0; e < episodes; ++e) {
    const int t = 2 + (e * 3) % 5;
    RowMatrixF states(t + 1, obs_dim);
    for (int i = 0; i <= t; ++i) {
      for (int j = 0; j < obs_dim; ++j)
        states(i, j) = 0.25f * e - 0.125f * i + 1.5f * j + 1e-3f * i * j;
    }
    Episode ep;
    ep.observations = states.topRows(t);
    ep.next_observations = states.bottomRows(t);
    for (int i = 0; i < t; ++i) {
      if (kind == ActionKind::kDiscrete) {
        ep.actions.push_back((i + e) % 3);
      }
      ep.rewards.push_back(0.1 * (i + 1) - 0.05 * e);
    }
    if (kind == ActionKind::kContinuous) {
      ep.continuous_actions.resize(t, act_dim);
      for (int i = 0; i < t; ++i) {
        for (int j = 0; j < act_dim; ++j)
          ep.continuous_actions(i, j) = -0.5f + 0.3f * i - 0.7f * j + 0.01f * e;
      }
    }
    ep.terminated = (e % 3 == 0) || (e % 4 == 3);
    ep.truncated = (e % 3 == 1) || (e % 4 == 3);
    ds.append_episode(ep);
  }
  return ds;
}

inline void expect_same_dataset(const Dataset& a, const Dataset& b, bool compare_env_id = true) {
  if (compare_env_id) {
    EXPECT_EQ(a.env_id, b.env_id);
  }
  EXPECT_EQ(a.action_kind, b.action_kind);
  EXPECT_EQ(a.num_actions, b.num_actions);
  EXPECT_TRUE(a.action_space() == b.action_space())
      << a.action_space().describe() << " vs " << b.action_space().describe();
  ASSERT_EQ(a.observations.rows(), b.observations.rows());
  ASSERT_EQ(a.observations.cols(), b.observations.cols());
  EXPECT_TRUE(a.observations == b.observations);
  EXPECT_EQ(a.has_next_observations(), b.has_next_observations());
  ASSERT_EQ(a.next_observations.rows(), b.next_observations.rows());
  EXPECT_TRUE(a.next_observations == b.next_observations);
  EXPECT_EQ(a.actions, b.actions);
  ASSERT_EQ(a.continuous_actions.rows(), b.continuous_actions.rows());
  ASSERT_EQ(a.continuous_actions.cols(), b.continuous_actions.cols());
  EXPECT_TRUE(a.continuous_actions == b.continuous_actions);
  EXPECT_EQ(a.rewards, b.rewards);
  EXPECT_EQ(a.terminated, b.terminated);
  EXPECT_EQ(a.truncated, b.truncated);
  EXPECT_EQ(a.episode_starts, b.episode_starts);
  EXPECT_EQ(a.time_index, b.time_index);
}

// One row of tests/data/gymnasium/CartPole-v1.csv.
struct RefRow {
  int episode = 0, t = 0;
  double state[4], next_state[4];
  int action = 0;
  double reward = 0;
  int terminated = 0, truncated = 0;
};

inline std::vector<RefRow> cartpole_v1_reference() {
  std::ifstream in(std::string(BATCHIRL_TEST_DATA) + "/gymnasium/CartPole-v1.csv");
  std::string line;
  std::getline(in,
               line);  // episode,t,state_0..3,action,reward,terminated,next_state_0..3,truncated
  std::vector<RefRow> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    RefRow r;
    r.episode = std::stoi(f[0]);
    r.t = std::stoi(f[1]);
    for (int j = 0; j < 4; ++j) r.state[j] = std::stod(f[2 + j]);
    r.action = std::stoi(f[6]);
    r.reward = std::stod(f[7]);
    r.terminated = std::stoi(f[8]);
    for (int j = 0; j < 4; ++j) r.next_state[j] = std::stod(f[9 + j]);
    r.truncated = std::stoi(f[13]);
    rows.push_back(r);
  }
  return rows;
}

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

inline CommandResult run_command(const std::string& command) {
  CommandResult r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, got);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string cli() { return BATCHIRL_CLI; }

inline bool python_has_h5py() {
  static const bool ok = run_command("/usr/bin/python3 -c 'import h5py, numpy'").exit_code == 0;
  return ok;
}

}  // namespace batchirl::testing
