// Format-independent entry points: load_dataset/save_dataset pick the D4RL, Minari or CSV
// reader/writer from the path (and a mimic_sepsis cohort from a .csv file's header), so tools and
// configs just name a file.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "batchirl/data/dataset.h"
#include "batchirl/data/mimic_sepsis_io.h"

namespace batchirl {

// kMimicSepsis is read-only: the cohort converts to any of the others, never back.
enum class DatasetFormat { kD4rl, kMinari, kCsv, kMimicSepsis };
const char* format_name(DatasetFormat format);
// "d4rl", "minari", "csv", "mimic-sepsis" (Error listing them otherwise).
DatasetFormat parse_format(const std::string& name);

// For reading: a directory -> Minari; .h5/.hdf5 -> Minari if its root holds episode_{i} groups,
// else D4RL; .csv -> mimic_sepsis if its header is one (traj plus o:/a:/r: columns), else CSV.
// Error for anything else or a missing path.
DatasetFormat detect_format_for_reading(const std::filesystem::path& path);
// For writing: .h5/.hdf5 -> D4RL; .csv -> CSV; no extension -> Minari dataset directory.
DatasetFormat detect_format_for_writing(const std::filesystem::path& path);

struct DatasetReadOptions {
  std::optional<DatasetFormat> format{};  // unset: detect_format_for_reading
  MimicSepsisSettings mimic_sepsis{};     // the task mapping of a mimic_sepsis cohort
  bool print_warnings = true;  // a reader's warnings (mimic_sepsis) to stderr, one line each
};

// Reads and validates (every reader validates).
Dataset load_dataset(const std::filesystem::path& path, const DatasetReadOptions& options = {});
// Validates, then writes atomically (temp file or temp directory, then rename).
void save_dataset(const std::filesystem::path& path, const Dataset& dataset);

}  // namespace batchirl
