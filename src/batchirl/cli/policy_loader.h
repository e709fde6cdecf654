// Resolves a --policy / --model argument to a Policy for an environment: "random", or a model file
// written by batchirl (methods/method.h load_policy_file: the model kinds and the JSON kinds the
// methods register).
#pragma once

#include <memory>
#include <string>

#include "batchirl/env/env.h"
#include "batchirl/rl/policy.h"

namespace batchirl::cli {

// Throws Error if the name is neither "random" nor a loadable model file, or if the policy's
// dimensions do not fit the environment.
std::shared_ptr<const Policy> load_policy_for_env(const std::string& name, const EnvSpec& spec);

}  // namespace batchirl::cli
