#include "batchirl/rl/gae.h"

#include "batchirl/core/error.h"

namespace batchirl::rl {

void gae(std::span<const double> rewards, std::span<const double> values, double bootstrap,
         double gamma, double lam, std::span<double> advantages, std::span<double> returns) {
  const std::size_t n = rewards.size();
  require(values.size() == n && advantages.size() == n && returns.size() == n,
          "gae: rewards ({}), values ({}), advantages ({}) and returns ({}) differ in length", n,
          values.size(), advantages.size(), returns.size());
  // The backward recursion A_t = δ_t + γλ·A_{t+1}, O(T).
  double next_value = bootstrap;
  double next_adv = 0.0;
  for (std::size_t i = n; i-- > 0;) {
    const double delta = rewards[i] + gamma * next_value - values[i];
    next_adv = delta + gamma * lam * next_adv;
    advantages[i] = next_adv;
    returns[i] = next_adv + values[i];
    next_value = values[i];
  }
}

}  // namespace batchirl::rl
