// The reward feature map φ(s,a) ∈ R^d that the IRL stages share: TRIL's learned features, or the
// hand-made bases of the baselines. The reward is r(s,a) = wᵀφ(s,a). Batched over raw
// observations; implementations apply their own normalisation. It lives in rl/ (below il/ and
// irl/) because TRIL (il/) implements it and the IRL stages and the offline solver's reward use it.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "batchirl/core/types.h"

namespace batchirl {

class FeatureMap {
 public:
  virtual ~FeatureMap() = default;
  virtual int dim() const = 0;
  virtual int num_actions() const = 0;
  virtual int obs_dim() const = 0;
  // out (n x dim) = φ(obs_i, actions_i) for each row i.
  virtual void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                        RowMatrixD& out) const = 0;
  virtual std::string name() const = 0;
};

}  // namespace batchirl
