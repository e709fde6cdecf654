#include "batchirl/cli/policy_loader.h"

#include <filesystem>

#include "batchirl/core/error.h"
#include "batchirl/methods/method.h"
#include "batchirl/rl/random_box_policy.h"
#include "batchirl/rl/rollout.h"

namespace batchirl::cli {

std::shared_ptr<const Policy> load_policy_for_env(const std::string& name, const EnvSpec& spec) {
  std::shared_ptr<const Policy> policy;
  if (name == "random") {
    policy = make_random_policy(spec.obs_dim, spec.action_space);
  } else {
    require(std::filesystem::exists(name),
            "policy '{}': neither 'random' nor an existing model file", name);
    // Any policy file batchirl writes (TRIL/BC, Q-network, support-constrained DQN, SCIRL rule).
    policy = load_policy_file(name);
  }
  require(policy->obs_dim() == spec.obs_dim && policy->num_actions() == spec.num_actions &&
              policy->action_space().same_kind_and_size(spec.action_space),
          "policy '{}' ({} obs, actions {}) does not fit {} ({} obs, actions {})", name,
          policy->obs_dim(), policy->action_space().describe(), spec.id, spec.obs_dim,
          spec.action_space.describe());
  return policy;
}

}  // namespace batchirl::cli
