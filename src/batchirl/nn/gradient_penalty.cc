#include "batchirl/nn/gradient_penalty.h"

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl::nn {

template <typename T>
GradientPenalty<T>::GradientPenalty(double step) : step_(step) {
  require(std::isfinite(step) && step > 0, "gradient penalty: step must be > 0, got {}", step);
}

template <typename T>
double GradientPenalty<T>::evaluate(Network<T>& net, int part, const ConstMatrixRef<T>& x,
                                    double weight, bool grads) {
  const auto& spec = net.architecture().parts.at(static_cast<std::size_t>(part));
  require(spec.source.empty() && spec.extra_dim == 0,
          "gradient penalty: part '{}' does not read the network input alone", spec.name);
  require(x.cols() == net.input_dim(part) && x.rows() > 0,
          "gradient penalty: {} x {} input for a part of {} inputs", x.rows(), x.cols(),
          net.input_dim(part));
  const Eigen::Index R = x.rows(), K = net.output_dim(part), n = K * R;
  // One copy of x per output, each block back-propagating a one-hot of its output.
  rep_.resize(n, x.cols());
  d_out_.setZero(n, K);
  for (Eigen::Index k = 0; k < K; ++k) {
    rep_.middleRows(k * R, R) = x;
    d_out_.col(k).segment(k * R, R).setOnes();
  }
  saved_grads_ = net.grads();  // the input-gradient pass must not leave parameter gradients
  net.forward(part, rep_);
  g_ = net.backward(part, d_out_);
  net.grads() = saved_grads_;
  Eigen::VectorXd norm(n);
  double p = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    norm[i] = static_cast<double>(g_.row(i).template cast<double>().norm());
    p += (norm[i] - 1) * (norm[i] - 1);
  }
  p /= static_cast<double>(n);
  if (!grads || weight == 0) return p;
  // probe_ = [x + h·u; x − h·u]; output k of row i gets ±c_i, c_i = weight·2(‖g_i‖ − 1)/n/(2h).
  probe_.resize(2 * n, x.cols());
  d_out_.setZero(2 * n, K);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double c = weight * (norm[i] - 1) / (static_cast<double>(n) * step_);
    const double scale = norm[i] > 0 ? step_ / norm[i] : 0.0;
    probe_.row(i) = rep_.row(i) + static_cast<T>(scale) * g_.row(i);
    probe_.row(n + i) = rep_.row(i) - static_cast<T>(scale) * g_.row(i);
    const Eigen::Index k = i / R;
    d_out_(i, k) = static_cast<T>(c);
    d_out_(n + i, k) = static_cast<T>(-c);
  }
  net.forward(part, probe_);
  net.backward(part, d_out_);
  return p;
}

template class GradientPenalty<float>;
template class GradientPenalty<double>;

}  // namespace batchirl::nn
