// Format-independent entry points: load_dataset/save_dataset pick the D4RL, Minari or CSV
// reader/writer from the path, so tools and configs just name a file.
#pragma once

#include <filesystem>

#include "batchirl/data/dataset.h"

namespace batchirl {

enum class DatasetFormat { kD4rl, kMinari, kCsv };
const char* format_name(DatasetFormat format);

// For reading: a directory -> Minari; .h5/.hdf5 -> Minari if its root holds episode_{i} groups,
// else D4RL; .csv -> CSV. Error for anything else or a missing path.
DatasetFormat detect_format_for_reading(const std::filesystem::path& path);
// For writing: .h5/.hdf5 -> D4RL; .csv -> CSV; no extension -> Minari dataset directory.
DatasetFormat detect_format_for_writing(const std::filesystem::path& path);

// Reads and validates (every reader validates).
Dataset load_dataset(const std::filesystem::path& path);
// Validates, then writes atomically (temp file or temp directory, then rename).
void save_dataset(const std::filesystem::path& path, const Dataset& dataset);

}  // namespace batchirl
