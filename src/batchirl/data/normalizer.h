// Per-dimension observation standardisation, z = (x - mean) / std, fitted on a dataset's
// observations (population std, ddof = 0, as numpy). Dimensions with std below a floor (constant
// features) get std = 1, so they pass through shifted but never blow up.
#pragma once

#include <vector>

#include "batchirl/data/dataset.h"

namespace batchirl {

struct NormalizerSettings {
  double std_floor = 1e-6;  // std below this is replaced by 1
};

// Plain data so that model files can store it (two float64 vectors of length obs_dim).
struct Normalizer {
  std::vector<double> mean;
  std::vector<double> std;

  int dim() const { return static_cast<int>(mean.size()); }
  // Fits on dataset.observations (accumulated in double). Error for an empty dataset.
  static Normalizer fit(const Dataset& dataset, const NormalizerSettings& settings = {});
  // mean 0, std 1 for every dimension.
  static Normalizer identity(int dim);

  // In place on every row (N x dim); Error if the width differs from dim().
  void apply(RowMatrixF& rows) const;
  void unapply(RowMatrixF& rows) const;
  // Both observation matrices of a dataset.
  void apply(Dataset& dataset) const;
};

}  // namespace batchirl
