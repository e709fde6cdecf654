// A diagonal Gaussian policy over Box actions, the shape of TRPO/PPO's MLP policies:
// a ~ N(μ(s), diag(σ²)), μ(s) the network's part "mean" on the (normalised) observation and
// σ = exp(log_std), the network's free vector "log_std", which does not depend on the state.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "batchirl/nn/architecture.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/policy.h"

namespace batchirl::rl {

class GaussianPolicy : public Policy {
 public:
  // Error unless network has a part "mean" on the network input and a vector "log_std" as wide
  // as the mean, or if normalizer's width differs from the input.
  explicit GaussianPolicy(nn::Network<float> network,
                          std::optional<nn::Normalizer> normalizer = std::nullopt);
  // The mean as an MLP (hidden widths with tanh, then a linear layer; no hidden layers: a mean
  // linear in s), log_std starting at log_std_init in every dimension.
  static nn::Architecture architecture(int obs_dim, int act_dim, std::vector<int> hidden = {},
                                       double log_std_init = 0.0);

  int num_actions() const override { return 0; }
  int obs_dim() const override { return obs_dim_; }
  // Box(-inf, inf, (act_dim,)): the support is unbounded, so rollouts clip a draw to their env's
  // Box (rl/rollout.h).
  ActionSpace action_space() const override;
  // Error: a Box policy has no probability table.
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  // Greedy: μ(s). Else μ(s) + σ·z with z = rng->normal(), row by row, dimension by dimension.
  void act(const RowMatrixF& obs, Pcg64* rng, ActionBatch& actions) const override;
  // Σ_j −(a_j − μ_j)²/(2σ_j²) − log σ_j − log(2π)/2, in double.
  void log_prob(const RowMatrixF& obs, const ActionBatch& actions,
                std::vector<double>& out) const override;
  std::string name() const override { return "gaussian"; }

  int act_dim() const { return act_dim_; }
  // μ(s) (n x act_dim) for raw observations.
  void mean(const RowMatrixF& obs, RowMatrixF& mu) const;
  // log σ, act_dim values.
  std::vector<double> log_std() const;
  const nn::Network<float>& network() const { return network_; }

 private:
  nn::Network<float> network_;
  std::optional<nn::Normalizer> normalizer_;
  int mean_part_ = 0, obs_dim_ = 0, act_dim_ = 0;
};

}  // namespace batchirl::rl
