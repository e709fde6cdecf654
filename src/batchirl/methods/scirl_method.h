// scirl — structured classification IRL (Klein et al. 2012; thesis §3.4.2): LSTD-μ of the expert
// with its next actions, a structured large-margin classifier on μ, reward r = wᵀφ. The final
// policy is the classifier's decision rule (policies/scirl_classifier.json); the offline DQN on
// the reward is policies/scirl_dqn.h5. Settings: [baseline] (features, pi0, lstd, scirl), [dqn].
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kScirlMethod[] = "scirl";
MethodResult run_scirl(const MethodContext& ctx);

}  // namespace batchirl
