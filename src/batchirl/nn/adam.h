// Adam (Kingma & Ba 2015) over a flat parameter vector, with the defaults of thesis Table 4.5.3
// (lr 3e-4, eps 1e-4), plus global-norm gradient clipping and Polyak (soft) target updates.
#pragma once

#include <cstdint>

#include "batchirl/core/settings.h"
#include "batchirl/nn/tensor.h"

namespace batchirl::nn {

struct AdamSettings {
  double lr = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-4;
  // true (default): TensorFlow / baselines MpiAdam form, which the authors' code ran:
  //   θ −= lr·sqrt(1−β2^t)/(1−β1^t) · m / (sqrt(v) + eps)   (eps outside sqrt, on the raw v)
  // false: Algorithm 1 of the paper:  θ −= lr · m̂ / (sqrt(v̂) + eps), m̂ = m/(1−β1^t), v̂ =
  // v/(1−β2^t). They differ only by where eps sits (eps_tf = eps_paper·sqrt(1−β2^t)).
  bool tf_epsilon = true;
};
BATCHIRL_SETTINGS(AdamSettings, lr, beta1, beta2, eps, tf_epsilon)

template <typename T>
class Adam {
 public:
  Adam() = default;
  Adam(const AdamSettings& settings, Eigen::Index num_params);

  // One update of params from grads (same size as num_params; throws Error otherwise).
  void step(Eigen::Ref<Vector<T>> params, const ConstVectorRef<T>& grads);

  const AdamSettings& settings() const { return settings_; }
  void set_lr(double lr) { settings_.lr = lr; }
  int64_t steps() const { return t_; }
  const Vector<T>& m() const { return m_; }
  const Vector<T>& v() const { return v_; }
  // Restores moments and step count (from a checkpoint); throws Error on a size mismatch.
  void restore(const ConstVectorRef<T>& m, const ConstVectorRef<T>& v, int64_t steps);

 private:
  AdamSettings settings_;
  Vector<T> m_, v_;
  int64_t t_ = 0;
};

// Scales grads by max_norm / ‖grads‖₂ when the global L2 norm exceeds max_norm (as TF's
// clip_by_global_norm). Returns the norm before clipping. max_norm must be positive.
template <typename T>
double clip_grad_norm(Vector<T>& grads, double max_norm);

// target ← τ·online + (1 − τ)·target, elementwise; throws Error on a size mismatch.
template <typename T>
void polyak_update(Vector<T>& target, const ConstVectorRef<T>& online, double tau);

extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace batchirl::nn
