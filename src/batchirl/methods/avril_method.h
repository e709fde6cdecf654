// avril — AVRIL (Chan & van der Schaar 2021, ICLR; il/avril.h): a variational reward posterior
// q(R|s) and a Q-network whose softmax is the policy, trained jointly on the train split's expert
// transitions by the negative ELBO with the TD-error likelihood, for a fixed number of steps. The
// answer is the Q-network's greedy policy (policies/avril.h5); the reward posterior's encoder is
// avril_reward.h5, its mean the recovered reward. The validation split is only evaluated.
// Settings: [avril] (il::AvrilSettings). Published (IQ-Learn Fig. 2, N = 1/3/7/10/15): CartPole
// 380/430/410/425/500, Acrobot −300/−150/−95/−75/−75, LunarLander −120/105/200/220/230.
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kAvrilMethod[] = "avril";
inline constexpr char kAvrilFile[] = "policies/avril.h5";
inline constexpr char kAvrilRewardFile[] = "avril_reward.h5";
MethodResult run_avril(const MethodContext& ctx);

}  // namespace batchirl
