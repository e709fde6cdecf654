#include "batchirl/nn/losses.h"

#include <cmath>
#include <numbers>

#include "batchirl/core/error.h"

namespace batchirl::nn {
namespace {

void check_labels(std::span<const int> labels, Eigen::Index rows, Eigen::Index classes,
                  const char* what) {
  require(static_cast<Eigen::Index>(labels.size()) == rows, "{}: {} labels for {} rows", what,
          labels.size(), rows);
  for (std::size_t b = 0; b < labels.size(); ++b)
    require(labels[b] >= 0 && labels[b] < classes, "{}: label[{}] = {} is outside [0, {})", what, b,
            labels[b], classes);
}

void check_same_shape(Eigen::Index r1, Eigen::Index c1, Eigen::Index r2, Eigen::Index c2,
                      const char* what) {
  require(r1 == r2 && c1 == c2, "{}: prediction is {}x{} but target is {}x{}", what, r1, c1, r2,
          c2);
}

}  // namespace

// The loss functions loop over rows: per-sample work is a handful of entries (|A| ≤ 25), and
// plain loops need no temporaries.

template <typename T>
void log_softmax(const ConstMatrixRef<T>& logits, RowMatrix<T>& out) {
  out.resize(logits.rows(), logits.cols());
  for (Eigen::Index b = 0; b < logits.rows(); ++b) {
    const T mx = logits.row(b).maxCoeff();
    const T lse = mx + std::log((logits.row(b).array() - mx).exp().sum());
    out.row(b) = logits.row(b).array() - lse;
  }
}

template <typename T>
void softmax(const ConstMatrixRef<T>& logits, RowMatrix<T>& probs) {
  probs.resize(logits.rows(), logits.cols());
  for (Eigen::Index b = 0; b < logits.rows(); ++b) {
    const T mx = logits.row(b).maxCoeff();
    probs.row(b) = (logits.row(b).array() - mx).exp();
    probs.row(b) /= probs.row(b).sum();
  }
}

template <typename T>
double softmax_cross_entropy(const ConstMatrixRef<T>& logits, std::span<const int> labels,
                             RowMatrix<T>& d_logits) {
  check_labels(labels, logits.rows(), logits.cols(), "softmax_cross_entropy");
  const Eigen::Index batch = logits.rows();
  d_logits.resize(batch, logits.cols());
  double total = 0;
  const T inv_batch = T(1) / static_cast<T>(batch);
  for (Eigen::Index b = 0; b < batch; ++b) {
    const T mx = logits.row(b).maxCoeff();
    const T lse = mx + std::log((logits.row(b).array() - mx).exp().sum());
    total += static_cast<double>(lse - logits(b, labels[b]));
    d_logits.row(b) = (logits.row(b).array() - lse).exp() * inv_batch;
    d_logits(b, labels[b]) -= inv_batch;
  }
  return total / static_cast<double>(batch);
}

template <typename T>
double mse(const ConstMatrixRef<T>& pred, const ConstMatrixRef<T>& target, RowMatrix<T>& d_pred,
           MseReduction reduction) {
  check_same_shape(pred.rows(), pred.cols(), target.rows(), target.cols(), "mse");
  const double denom = reduction == MseReduction::kMeanAll
                           ? static_cast<double>(pred.rows()) * static_cast<double>(pred.cols())
                           : static_cast<double>(pred.rows());
  d_pred = pred - target;
  const double loss = d_pred.template cast<double>().squaredNorm() / denom;
  d_pred *= static_cast<T>(2.0 / denom);
  return loss;
}

template <typename T>
double gaussian_nll(const ConstMatrixRef<T>& mean, const ConstVectorRef<T>& log_std,
                    const ConstMatrixRef<T>& target, RowMatrix<T>& d_mean, Vector<T>& d_log_std) {
  check_same_shape(mean.rows(), mean.cols(), target.rows(), target.cols(), "gaussian_nll");
  require(log_std.size() == mean.cols(), "gaussian_nll: log_std has {} entries for {} dimensions",
          log_std.size(), mean.cols());
  const Eigen::Index batch = mean.rows(), dim = mean.cols();
  const T inv_batch = T(1) / static_cast<T>(batch);
  d_mean.resize(batch, dim);
  d_log_std.setZero(dim);
  double total = 0;
  for (Eigen::Index b = 0; b < batch; ++b) {
    for (Eigen::Index d = 0; d < dim; ++d) {
      const T inv_sigma = std::exp(-log_std[d]);
      const T z = (target(b, d) - mean(b, d)) * inv_sigma;
      total += static_cast<double>(log_std[d]) + 0.5 * static_cast<double>(z) * z;
      d_mean(b, d) = -z * inv_sigma * inv_batch;
      d_log_std[d] += (T(1) - z * z) * inv_batch;
    }
  }
  const double half_log_2pi = 0.5 * std::log(2.0 * std::numbers::pi);
  return total / static_cast<double>(batch) + half_log_2pi * static_cast<double>(dim);
}

template <typename T>
double huber_selected(const ConstMatrixRef<T>& q, std::span<const int> actions,
                      const ConstVectorRef<T>& targets, const ConstVectorRef<T>& weights,
                      RowMatrix<T>& d_q, Vector<T>& td, double delta_d) {
  const T delta = static_cast<T>(delta_d);
  const Eigen::Index batch = q.rows();
  check_labels(actions, batch, q.cols(), "huber_selected");
  require(targets.size() == batch, "huber_selected: {} targets for {} rows", targets.size(), batch);
  require(weights.size() == 0 || weights.size() == batch, "huber_selected: {} weights for {} rows",
          weights.size(), batch);
  require(delta > T(0), "huber_selected: delta must be positive");
  d_q.setZero(batch, q.cols());
  td.resize(batch);
  const T inv_batch = T(1) / static_cast<T>(batch);
  double total = 0;
  for (Eigen::Index b = 0; b < batch; ++b) {
    const T w = weights.size() == 0 ? T(1) : weights[b];
    const T x = q(b, actions[b]) - targets[b];
    td[b] = x;
    const T ax = std::abs(x);
    const T loss = ax <= delta ? T(0.5) * x * x : delta * (ax - T(0.5) * delta);
    const T grad = ax <= delta ? x : (x > T(0) ? delta : -delta);
    total += static_cast<double>(w) * static_cast<double>(loss);
    d_q(b, actions[b]) = w * grad * inv_batch;
  }
  return total / static_cast<double>(batch);
}

template <typename T>
void one_hot(std::span<const int> labels, int num_classes, RowMatrix<T>& out) {
  check_labels(labels, static_cast<Eigen::Index>(labels.size()), num_classes, "one_hot");
  out.setZero(static_cast<Eigen::Index>(labels.size()), num_classes);
  for (std::size_t b = 0; b < labels.size(); ++b) out(b, labels[b]) = T(1);
}

#define BATCHIRL_NN_LOSSES(T)                                                               \
  template void softmax<T>(const ConstMatrixRef<T>&, RowMatrix<T>&);                        \
  template void log_softmax<T>(const ConstMatrixRef<T>&, RowMatrix<T>&);                    \
  template double softmax_cross_entropy<T>(const ConstMatrixRef<T>&, std::span<const int>,  \
                                           RowMatrix<T>&);                                  \
  template double mse<T>(const ConstMatrixRef<T>&, const ConstMatrixRef<T>&, RowMatrix<T>&, \
                         MseReduction);                                                     \
  template double gaussian_nll<T>(const ConstMatrixRef<T>&, const ConstVectorRef<T>&,       \
                                  const ConstMatrixRef<T>&, RowMatrix<T>&, Vector<T>&);     \
  template double huber_selected<T>(const ConstMatrixRef<T>&, std::span<const int>,         \
                                    const ConstVectorRef<T>&, const ConstVectorRef<T>&,     \
                                    RowMatrix<T>&, Vector<T>&, double);                     \
  template void one_hot<T>(std::span<const int>, int, RowMatrix<T>&);

BATCHIRL_NN_LOSSES(float)
BATCHIRL_NN_LOSSES(double)
#undef BATCHIRL_NN_LOSSES

}  // namespace batchirl::nn
