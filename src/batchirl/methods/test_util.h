// Shared fixtures of the method tests (header-only; not part of the library): recorded CartPole-v0
// demonstrations of a hand-written balancing policy and settings small enough for seconds.
#pragma once

#include <unistd.h>

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/methods/run_settings.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl::test_util {
namespace fs = std::filesystem;
using nlohmann::json;

inline Dataset lean_demos(int episodes) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = episodes;
  s.seed = 7;
  return collect_episodes(*env, LeanCartPolePolicy(), s);
}

inline Dataset demos(int episodes) { return lean_demos(episodes); }

// Small iteration counts keep the tests fast; the code path is the full one.
inline IrlConfig small_config() {
  IrlConfig c;
  c.quiet = true;
  c.tril.max_iterations = 1500;
  c.dsfn.max_iterations = 1000;
  c.dqn.max_iterations = 1000;
  c.al.max_iterations = 2;
  c.al.stop_rule = StopRule::kNone;  // force the IRL iterations to run
  return c;
}

// The baselines: a smaller TRIL/BC (π0) and at most two IRL iterations keep these fast.
inline IrlConfig baseline_config(const std::string& method) {
  IrlConfig c = small_config();
  c.method = method;
  c.tril.max_iterations = 500;
  return c;
}

inline std::filesystem::path fresh_dir(const std::string& name) {
  // The process id keeps concurrent test runs (several checkouts on one machine) apart.
  std::filesystem::path d = std::filesystem::temp_directory_path() /
                            ("batchirl_method_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

inline Eigen::VectorXd json_vector(const nlohmann::json& j) {
  std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace batchirl::test_util
