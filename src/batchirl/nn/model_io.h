// Saving and loading a Network as a versioned HDF5 file that h5py + numpy alone can evaluate
// (scripts/batchirl_policy.py). Layout (format_version 1):
//   /                 attrs: format = "batchirl-model", format_version = 1 (int64),
//                            architecture = JSON (nn/architecture.h), scalar = "float32"|"float64",
//                            metadata = free string (may be empty)
//   /parts/<name>/layers/<i>/W   [in, out]   y = act(x @ W + b), x = [source | extra]
//   /parts/<name>/layers/<i>/b   [out]
//   /vectors/<name>              [size]      free vectors, e.g. a Gaussian head's log_std
//   /normalizer/mean, /std       [input_dim] float64, optional; attr clip (float64, 0 = none):
//                                 the network sees clip((s − mean) / std, −clip, clip)
// Strings are variable-length UTF-8; numbers are little-endian IEEE of the network's scalar type.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "batchirl/nn/network.h"

namespace batchirl::nn {

inline constexpr const char* kModelFormat = "batchirl-model";
inline constexpr int kModelFormatVersion = 1;

// Input standardisation that travels with a model (the authors clip to ±5).
struct Normalizer {
  Eigen::VectorXd mean, std;
  double clip = 0.0;  // 0 = no clipping
  // In place, elementwise in T: x ← clip((x − T(mean)) / T(std)); the numpy script does the same.
  template <typename T>
  void apply(RowMatrix<T>& x) const;
};

// From per-dimension statistics (e.g. batchirl::Normalizer::fit on a train split).
Normalizer make_normalizer(const std::vector<double>& mean, const std::vector<double>& std,
                           double clip = 0.0);

struct ModelExtras {
  std::optional<Normalizer> normalizer;
  std::string metadata;  // e.g. JSON with training settings; stored verbatim
};

template <typename T>
struct LoadedModel {
  Network<T> network;
  ModelExtras extras;
};

// Writes atomically (temporary file + rename); throws Error naming the path on failure.
template <typename T>
void save_model(const std::filesystem::path& path, const Network<T>& network,
                const ModelExtras& extras = {});

// Reads and checks everything: format, version, architecture, every dataset's presence, type,
// shape and finiteness, the normaliser's shapes and std > 0. Any problem → Error naming the file
// and the field. A float32 file loads into Network<double> exactly; the reverse rounds.
template <typename T>
LoadedModel<T> load_model(const std::filesystem::path& path);

}  // namespace batchirl::nn
