// Plain matrix types shared by every layer. Row-major so that one row is one sample (transition,
// observation), matching the flat HDF5 layouts and making a batch a contiguous block of rows.
#pragma once

#include <Eigen/Core>

namespace batchirl {

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatrixD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace batchirl
