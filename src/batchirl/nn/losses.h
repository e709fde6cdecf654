// Heads and losses. A head is a part's raw output read as: logits of a categorical (softmax), the
// mean of a Gaussian with a state-independent log-std vector, or a linear value (Q-values,
// successor features). Each loss returns its value (accumulated in double) and overwrites
// dL/d(head output) in a caller-owned buffer that is reused once its size is warm.
#pragma once

#include <span>
#include <vector>

#include "batchirl/nn/tensor.h"

namespace batchirl::nn {

// --- categorical head -----------------------------------------------------------------------
// probs = softmax(logits) row-wise, shifted by the row max so exp never overflows.
template <typename T>
void softmax(const ConstMatrixRef<T>& logits, RowMatrix<T>& probs);
// out = log softmax(logits) = x − max − log Σ exp(x − max).
template <typename T>
void log_softmax(const ConstMatrixRef<T>& logits, RowMatrix<T>& out);
// mean_b −log softmax(logits_b)[label_b]; d_logits = (softmax − onehot(label)) / B.
// Throws Error if a label is outside [0, logits.cols()) or labels.size() != logits.rows().
template <typename T>
double softmax_cross_entropy(const ConstMatrixRef<T>& logits, std::span<const int> labels,
                             RowMatrix<T>& d_logits);

// --- linear / Gaussian heads ----------------------------------------------------------------
enum class MseReduction {
  kMeanAll,               // Σ (p − t)² / (B·D), as tf.reduce_mean (TRIL's transition loss)
  kSumFeaturesMeanBatch,  // Σ (p − t)² / B: per-sample squared norm, batch mean (DSFN's TD loss)
};
template <typename T>
double mse(const ConstMatrixRef<T>& pred, const ConstMatrixRef<T>& target, RowMatrix<T>& d_pred,
           MseReduction reduction = MseReduction::kMeanAll);

// Gaussian N(mean_b, diag(exp(log_std))²) negative log-likelihood of target, batch mean:
// mean_b Σ_d [log σ_d + ½ ((x − μ)/σ_d)² + ½ log 2π]. d_log_std has one entry per dimension
// (the log-std is shared by all states). Plain MSE on the mean is mse(mean, target, ...).
template <typename T>
double gaussian_nll(const ConstMatrixRef<T>& mean, const ConstVectorRef<T>& log_std,
                    const ConstMatrixRef<T>& target, RowMatrix<T>& d_mean, Vector<T>& d_log_std);

// --- Q head ---------------------------------------------------------------------------------
// Huber loss (δ = 1 by default: ½x² for |x| ≤ δ, δ(|x| − ½δ) beyond) on the TD error
// td_b = q(b, actions_b) − targets_b, weighted batch mean mean_b w_b·huber(td_b) (w = 1 if weights
// is empty: PER importance weights otherwise). td receives the per-sample TD errors (for PER
// priorities); d_q is zero except at the chosen actions. As baselines' deepq build_train.
template <typename T>
double huber_selected(const ConstMatrixRef<T>& q, std::span<const int> actions,
                      const ConstVectorRef<T>& targets, const ConstVectorRef<T>& weights,
                      RowMatrix<T>& d_q, Vector<T>& td, double delta = 1.0);

// --- helpers --------------------------------------------------------------------------------
// out (n × num_classes) = onehot(labels); throws Error on a label out of range.
template <typename T>
void one_hot(std::span<const int> labels, int num_classes, RowMatrix<T>& out);
// out[b] = index of the largest entry of row b; ties go to the lowest index (as numpy.argmax).
template <typename Derived>
void argmax_rows(const Eigen::DenseBase<Derived>& m, std::vector<int>& out) {
  out.resize(m.rows());
  for (Eigen::Index b = 0; b < m.rows(); ++b) {
    Eigen::Index best = 0;
    for (Eigen::Index a = 1; a < m.cols(); ++a)
      if (m(b, a) > m(b, best)) best = a;
    out[b] = static_cast<int>(best);
  }
}

}  // namespace batchirl::nn
