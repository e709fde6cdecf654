#include "batchirl/data/io.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "batchirl/core/error.h"
#include "batchirl/data/csv_io.h"
#include "batchirl/data/d4rl_io.h"
#include "batchirl/data/h5_util.h"
#include "batchirl/data/minari_io.h"

namespace batchirl {

namespace fs = std::filesystem;

namespace {

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool has_episode_groups(const fs::path& path) {
  H5::H5File file = h5::open_for_reading(path);
  try {
    return h5::is_group(file, "episode_0") ||
           (file.getNumObjs() > 0 && file.getObjnameByIdx(0).rfind("episode_", 0) == 0);
  } catch (const H5::Exception& e) {
    fail("{}: cannot list the file's root: {}", path.string(), e.getDetailMsg());
  }
}

}  // namespace

const char* format_name(DatasetFormat format) {
  switch (format) {
    case DatasetFormat::kD4rl:
      return "d4rl";
    case DatasetFormat::kMinari:
      return "minari";
    case DatasetFormat::kCsv:
      return "csv";
    case DatasetFormat::kMimicSepsis:
      return "mimic-sepsis";
  }
  return "?";
}

DatasetFormat parse_format(const std::string& name) {
  for (DatasetFormat f : {DatasetFormat::kD4rl, DatasetFormat::kMinari, DatasetFormat::kCsv,
                          DatasetFormat::kMimicSepsis}) {
    if (name == format_name(f)) return f;
  }
  fail("unknown dataset format '{}' (expected d4rl, minari, csv or mimic-sepsis)", name);
}

DatasetFormat detect_format_for_reading(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return DatasetFormat::kMinari;
  require(fs::exists(path, ec), "{}: no such file or directory", path.string());
  const std::string ext = lower_extension(path);
  if (ext == ".csv") {
    return is_mimic_sepsis_header(read_first_line(path)) ? DatasetFormat::kMimicSepsis
                                                         : DatasetFormat::kCsv;
  }
  if (ext == ".h5" || ext == ".hdf5") {
    return has_episode_groups(path) ? DatasetFormat::kMinari : DatasetFormat::kD4rl;
  }
  fail("{}: unknown dataset format (expected .hdf5/.h5, .csv or a Minari directory)",
       path.string());
}

DatasetFormat detect_format_for_writing(const fs::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".csv") return DatasetFormat::kCsv;
  if (ext == ".h5" || ext == ".hdf5") {
    require(path.filename() != "main_data.hdf5",
            "{}: to write a Minari dataset, name its directory (it gets data/main_data.hdf5)",
            path.string());
    return DatasetFormat::kD4rl;
  }
  require(ext.empty(),
          "{}: unknown output format '{}' (use .hdf5/.h5 for D4RL, .csv, or a directory name "
          "without extension for Minari)",
          path.string(), ext);
  return DatasetFormat::kMinari;
}

Dataset load_dataset(const fs::path& path, const DatasetReadOptions& options) {
  switch (options.format ? *options.format : detect_format_for_reading(path)) {
    case DatasetFormat::kD4rl:
      return read_d4rl(path);
    case DatasetFormat::kMinari:
      return read_minari(path);
    case DatasetFormat::kCsv:
      return read_csv(path);
    case DatasetFormat::kMimicSepsis: {
      MimicSepsisCohort cohort = read_mimic_sepsis(path, options.mimic_sepsis);
      if (options.print_warnings) {
        for (const std::string& w : cohort.warnings)
          std::fprintf(stderr, "batchirl: warning: %s\n", w.c_str());
      }
      return std::move(cohort.dataset);
    }
  }
  fail("{}: unreachable", path.string());
}

void save_dataset(const fs::path& path, const Dataset& dataset) {
  switch (detect_format_for_writing(path)) {
    case DatasetFormat::kD4rl:
      return write_d4rl(path, dataset);
    case DatasetFormat::kMinari:
      return write_minari(path, dataset);
    case DatasetFormat::kCsv:
      return write_csv(path, dataset);
    case DatasetFormat::kMimicSepsis:
      break;  // never detected for writing
  }
  fail("{}: cannot write the mimic-sepsis format (it is read-only)", path.string());
}

}  // namespace batchirl
