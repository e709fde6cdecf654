// Generalised advantage estimation (Schulman et al. 2016) over one episode, with Gymnasium's
// terminated/truncated distinction: a terminated episode's last state has value 0, a truncated
// one (time limit, or a batch cut) is bootstrapped with the value of the state it stopped in.
#pragma once

#include <span>

namespace batchirl::rl {

// For t = 0..T−1 with values[t] = V(s_t) and bootstrap = V(s_T) (0 if s_T is terminal):
//   δ_t = r_t + γ·V(s_{t+1}) − V(s_t),   A_t = Σ_k (γλ)^k δ_{t+k},   R_t = A_t + V(s_t)
// (R_t, the λ-return, is the value function's regression target). All spans of length T (Error
// otherwise); advantages and returns are written, not accumulated.
void gae(std::span<const double> rewards, std::span<const double> values, double bootstrap,
         double gamma, double lam, std::span<double> advantages, std::span<double> returns);

}  // namespace batchirl::rl
