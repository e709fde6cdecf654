#include "batchirl/data/normalizer.h"

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl {

Normalizer Normalizer::fit(const Dataset& ds, const NormalizerSettings& settings) {
  const int64_t n = ds.observations.rows();
  const int d = ds.obs_dim();
  require(n > 0, "normalizer: cannot fit on an empty dataset");
  // Two passes in double: the mean, then squared deviations (stable for large offsets).
  Eigen::VectorXd mean = ds.observations.cast<double>().colwise().sum().transpose() / n;
  Eigen::VectorXd var = Eigen::VectorXd::Zero(d);
  for (int64_t i = 0; i < n; ++i) {
    var += (ds.observations.row(i).cast<double>().transpose() - mean).array().square().matrix();
  }
  var /= static_cast<double>(n);
  Normalizer out;
  out.mean.assign(mean.data(), mean.data() + d);
  out.std.resize(d);
  for (int j = 0; j < d; ++j) {
    const double s = std::sqrt(var[j]);
    out.std[j] = s < settings.std_floor ? 1.0 : s;
  }
  return out;
}

Normalizer Normalizer::identity(int dim) {
  Normalizer out;
  out.mean.assign(dim, 0.0);
  out.std.assign(dim, 1.0);
  return out;
}

void Normalizer::apply(RowMatrixF& rows) const {
  require(rows.cols() == dim(), "normalizer: rows have {} columns, normalizer has {}", rows.cols(),
          dim());
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    for (int j = 0; j < dim(); ++j) {
      rows(i, j) = static_cast<float>((static_cast<double>(rows(i, j)) - mean[j]) / std[j]);
    }
  }
}

void Normalizer::unapply(RowMatrixF& rows) const {
  require(rows.cols() == dim(), "normalizer: rows have {} columns, normalizer has {}", rows.cols(),
          dim());
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    for (int j = 0; j < dim(); ++j) {
      rows(i, j) = static_cast<float>(static_cast<double>(rows(i, j)) * std[j] + mean[j]);
    }
  }
}

void Normalizer::apply(Dataset& ds) const {
  apply(ds.observations);
  if (ds.has_next_observations()) apply(ds.next_observations);
}

}  // namespace batchirl
