#include "batchirl/cli/policy_loader.h"

#include <filesystem>

#include "batchirl/core/error.h"
#include "batchirl/methods/method.h"

namespace batchirl::cli {

std::shared_ptr<const Policy> load_policy_for_env(const std::string& name, const EnvSpec& spec) {
  std::shared_ptr<const Policy> policy;
  if (name == "random") {
    policy = std::make_shared<RandomPolicy>(spec.obs_dim, spec.num_actions);
  } else {
    require(std::filesystem::exists(name),
            "policy '{}': neither 'random' nor an existing model file", name);
    // Any policy file batchirl writes (TRIL/BC, Q-network, support-constrained DQN, SCIRL rule).
    policy = load_policy_file(name);
  }
  require(policy->obs_dim() == spec.obs_dim && policy->num_actions() == spec.num_actions,
          "policy '{}' ({} obs, {} actions) does not fit {} ({} obs, {} actions)", name,
          policy->obs_dim(), policy->num_actions(), spec.id, spec.obs_dim, spec.num_actions);
  return policy;
}

}  // namespace batchirl::cli
