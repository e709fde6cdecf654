// valuedice — offline ValueDICE (Kostrikov, Nachum & Tompson 2020, ICLR; il/valuedice.h): a policy
// and a ν network at the saddle point of the Donsker-Varadhan form of −KL(d^π ‖ d^E) over the
// train split's expert transitions and episode starts, for a fixed number of steps. The answer is
// the policy's greedy action (policies/valuedice.h5); ν is valuedice_nu.h5. It learns no reward.
// The validation split is only evaluated (J, top-1). Settings: [valuedice]
// (il::ValueDiceSettings). Published (IQ-Learn Fig. 2, N = 1/3/7/10/15): CartPole
// 170/360/410/470/500, Acrobot −140/−110/−105/−75/−75, LunarLander −200/135/210/230/250.
#pragma once

#include "batchirl/methods/method.h"

namespace batchirl {

inline constexpr char kValueDiceMethod[] = "valuedice";
inline constexpr char kValueDiceFile[] = "policies/valuedice.h5";
inline constexpr char kValueDiceNuFile[] = "valuedice_nu.h5";
MethodResult run_valuedice(const MethodContext& ctx);

}  // namespace batchirl
