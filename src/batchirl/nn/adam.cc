#include "batchirl/nn/adam.h"

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl::nn {

template <typename T>
Adam<T>::Adam(const AdamSettings& settings, Eigen::Index num_params) : settings_(settings) {
  require(settings.lr >= 0 && settings.beta1 >= 0 && settings.beta1 < 1 && settings.beta2 >= 0 &&
              settings.beta2 < 1 && settings.eps > 0,
          "adam: need lr >= 0, 0 <= beta1, beta2 < 1 and eps > 0 (got lr {}, betas {}, {}, eps {})",
          settings.lr, settings.beta1, settings.beta2, settings.eps);
  m_.setZero(num_params);
  v_.setZero(num_params);
}

template <typename T>
void Adam<T>::step(Eigen::Ref<Vector<T>> params, const ConstVectorRef<T>& grads) {
  require(params.size() == m_.size() && grads.size() == m_.size(),
          "adam: {} parameters and {} gradients for an optimiser of {}", params.size(),
          grads.size(), m_.size());
  ++t_;
  const T b1 = static_cast<T>(settings_.beta1), b2 = static_cast<T>(settings_.beta2);
  m_ = b1 * m_ + (T(1) - b1) * grads;
  v_ = b2 * v_ + (T(1) - b2) * grads.cwiseProduct(grads);
  // Bias corrections in double: β^t underflows gracefully and costs nothing per element.
  const double c1 = 1.0 - std::pow(settings_.beta1, static_cast<double>(t_));
  const double c2 = 1.0 - std::pow(settings_.beta2, static_cast<double>(t_));
  if (settings_.tf_epsilon) {
    const T lr_t = static_cast<T>(settings_.lr * std::sqrt(c2) / c1);
    const T eps = static_cast<T>(settings_.eps);
    params.array() -= lr_t * m_.array() / (v_.array().sqrt() + eps);
  } else {
    const T lr = static_cast<T>(settings_.lr), eps = static_cast<T>(settings_.eps);
    const T inv_c1 = static_cast<T>(1.0 / c1), inv_c2 = static_cast<T>(1.0 / c2);
    params.array() -= lr * (m_.array() * inv_c1) / ((v_.array() * inv_c2).sqrt() + eps);
  }
}

template <typename T>
void Adam<T>::restore(const ConstVectorRef<T>& m, const ConstVectorRef<T>& v, int64_t steps) {
  require(m.size() == m_.size() && v.size() == v_.size() && steps >= 0,
          "adam: restoring {}/{} moments (step {}) into an optimiser of {}", m.size(), v.size(),
          steps, m_.size());
  m_ = m;
  v_ = v;
  t_ = steps;
}

template <typename T>
double clip_grad_norm(Vector<T>& grads, double max_norm) {
  require(max_norm > 0, "clip_grad_norm: max_norm must be positive, got {}", max_norm);
  const double norm = std::sqrt(grads.template cast<double>().squaredNorm());
  if (norm > max_norm) grads *= static_cast<T>(max_norm / norm);
  return norm;
}

template <typename T>
void polyak_update(Vector<T>& target, const ConstVectorRef<T>& online, double tau) {
  require(target.size() == online.size(), "polyak_update: target has {} parameters, online {}",
          target.size(), online.size());
  require(tau >= 0 && tau <= 1, "polyak_update: tau must be in [0, 1], got {}", tau);
  const T t = static_cast<T>(tau);
  target = t * online + (T(1) - t) * target;
}

template class Adam<float>;
template class Adam<double>;
template double clip_grad_norm<float>(Vector<float>&, double);
template double clip_grad_norm<double>(Vector<double>&, double);
template void polyak_update<float>(Vector<float>&, const ConstVectorRef<float>&, double);
template void polyak_update<double>(Vector<double>&, const ConstVectorRef<double>&, double);

}  // namespace batchirl::nn
