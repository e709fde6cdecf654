// Matrix types of the neural-network core. A batch is batch × features, row-major: one sample is
// one contiguous row (the same layout as batchirl::RowMatrixF and the HDF5 datasets), and a
// single-sample forward is a contiguous row-vector × matrix product.
#pragma once

#include <Eigen/Core>
#include <type_traits>

namespace batchirl::nn {

template <typename T>
using RowMatrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename T>
using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;

// Read-only views accepted at API boundaries (no copy for RowMatrix or contiguous row blocks).
// Wrapped in type_identity so that function templates deduce T from their other arguments (a
// RowMatrix<float> argument converts to the Ref but cannot deduce through it).
template <typename T>
using ConstMatrixRef = std::type_identity_t<Eigen::Ref<const RowMatrix<T>>>;
template <typename T>
using ConstVectorRef = std::type_identity_t<Eigen::Ref<const Vector<T>>>;

}  // namespace batchirl::nn
