// The input-gradient penalty of WGAN-GP (Gulrajani et al. 2017) as ValueDICE uses it on ν:
//   P = mean over rows r and outputs k of (‖∂y_k/∂x at x_r‖ − 1)²,
// for one part of a network that reads the network input. P itself is exact (one backward pass
// to the input). Its parameter gradient needs the mixed second derivative, which this nn has no
// double backprop for, so it is taken as the central difference of parameter gradients along
// each row's unit gradient direction u = g/‖g‖:
//   ∂‖g‖/∂θ = ∂(g·u)/∂θ = ∂/∂θ [(y(x + h·u) − y(x − h·u)) / 2h] + O(h²)   (u held fixed),
// which is exact wherever the activations are linear along the segment (ReLU's pieces) and
// O(h) at an ELU kink. Cost: one forward/backward on K·R rows for P and one on 2·K·R rows for
// its gradient (K outputs, R rows).
#pragma once

#include "batchirl/nn/network.h"

namespace batchirl::nn {

template <typename T>
class GradientPenalty {
 public:
  // step = h above, in the units of the network's input.
  explicit GradientPenalty(double step = 1e-3);

  // P on the rows of x; with grads it adds weight·∂P/∂θ into net.grads() and leaves the rest of
  // net.grads() as it was. part must read the network input with no extra input.
  double evaluate(Network<T>& net, int part, const ConstMatrixRef<T>& x, double weight, bool grads);

  // The gradients ∂y_k/∂x of the last evaluate, row k·R + r for output k at row r.
  const RowMatrix<T>& input_gradients() const { return g_; }

 private:
  double step_;
  RowMatrix<T> rep_, d_out_, g_, probe_;
  Vector<T> saved_grads_;
};

extern template class GradientPenalty<float>;
extern template class GradientPenalty<double>;

}  // namespace batchirl::nn
