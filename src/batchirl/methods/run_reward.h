// The reward a finished run learned, read back from its directory: r(s,a) = wᵀφ(s,a) with w from
// reward_weights.json and φ rebuilt as the method built it — tril+dsfn: TRIL's φ of tril.h5 in the
// run's `features` mode; lstd-mu / scirl: [baseline] features = "basis" → the env's basis refitted
// from the run's seed (irl::basis_recipe_for_env), "tril" → TRIL's φ of tril.h5 (pi0 = "tril") or
// tril_features.h5 (pi0 = "bc"), through the same loader as the baselines' policy files.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "batchirl/rl/feature_map.h"

namespace batchirl {

struct RunReward {
  std::string method;  // config.toml's method
  std::string env_id;  // result.json's env_id (the dataset's)
  uint64_t seed = 0;   // the run's seed
  std::string data;    // result.json's data: the dataset the run learned from ("" if unnamed)
  // result.json's data_episodes (the run was given the file's first that many; 0 = all, as runs
  // written before it was recorded) and train ∪ validation episode ids among them (sorted; empty
  // if not recorded): the batch the method saw, without the test episodes.
  int data_episodes = 0;
  std::vector<int> seen_episodes;
  std::shared_ptr<const FeatureMap> phi;
  Eigen::VectorXd w;
};

// True for the methods whose run directory holds a reward (tril+dsfn, lstd-mu, scirl).
bool method_learns_reward(const std::string& method);

// Error (one line, naming the run) for a missing or unfinished run, a method that learns no
// reward ("run DIR: method tril learns no reward"), a reward_weights.json that does not match φ,
// or a run trained on another env than env_id (empty: no check).
RunReward load_run_reward(const std::filesystem::path& run_dir, const std::string& env_id = "");

}  // namespace batchirl
