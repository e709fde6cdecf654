// The thesis's navigation task (env/hypercube_nav.h) from the learner's side: demonstrations of
// the hand-crafted expert, and the time-to-goal metric of Table 5.4.1 (mean steps to the goal,
// normalised by the expert's on the same start seeds).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "batchirl/data/dataset.h"
#include "batchirl/rl/policy.h"

namespace batchirl::il {

// True for the registered HypercubeNav-* ids.
bool is_hypercube_env(const std::string& env_id);

// `episodes` episodes of the expert (who acts on the true state) as the env shows them (noisy
// observations, nuisance dimensions included), episode e started with reset(seed + e). Error if
// env_id is not a HypercubeNav id.
Dataset hypercube_expert_demos(const std::string& env_id, int episodes, uint64_t seed);

// The same expert as a Policy on the env's state (eval/collect.h's PolicyInput::kState: its
// obs_dim is the state's width), greedy (one-hot probabilities), for `batchirl demos --policy
// expert`. Error if env_id is not a HypercubeNav id.
std::shared_ptr<Policy> hypercube_expert_policy(const std::string& env_id);

struct TimeToGoal {
  std::vector<int> steps;  // per episode; the time limit where the goal was not reached
  double mean_steps = 0;
  double reached_fraction = 0;
};
// Mean steps and reached fraction of per-episode step counts (an episode reached the goal when it
// took fewer than `limit`, the time limit, steps). Error for no episodes.
TimeToGoal summarize_time_to_goal(std::vector<int> steps, int limit);
// The expert's, and a policy's (sampling from π if stochastic, else greedy), over `episodes`
// episodes started with reset(seed + e).
TimeToGoal hypercube_expert_time_to_goal(const std::string& env_id, int episodes, uint64_t seed);
TimeToGoal policy_time_to_goal(const std::string& env_id, const Policy& policy, int episodes,
                               uint64_t seed, bool stochastic);

}  // namespace batchirl::il
