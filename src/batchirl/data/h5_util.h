// Small helpers over the HDF5 C++ API shared by the D4RL and Minari readers/writers: typed reads
// with shape checks, h5py-compatible bools (enum over int8 {FALSE=0, TRUE=1}) and strings, and
// every HDF5 exception turned into an Error naming the file and the field.
#pragma once

#include <H5Cpp.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace batchirl::h5 {

// Silences HDF5's own error-stack printing (errors reach the user as batchirl::Error instead).
void quiet();

// Runs read() and turns any HDF5 exception that a helper below did not already name into
// Error("<source>: corrupt HDF5 file: <detail>"): the backstop of each reader's entry point, so
// that no corrupt structure (found by fuzzing: a damaged object header met in openDataSet)
// escapes as a foreign exception.
[[noreturn]] void fail_corrupt(std::string_view source, const H5::Exception& e);
template <typename F>
auto guard(std::string_view source, F&& read) {
  try {
    return read();
  } catch (const H5::Exception& e) {
    fail_corrupt(source, e);
  }
}

// Opens an existing HDF5 file read-only; Error if missing, unreadable or not HDF5.
H5::H5File open_for_reading(const std::filesystem::path& path);

// True if the path (may contain '/') names a link under loc; false otherwise.
bool exists(const H5::Group& loc, const std::string& path);
bool is_dataset(const H5::Group& loc, const std::string& path);
bool is_group(const H5::Group& loc, const std::string& path);

// A numeric dataset read into memory, converted by HDF5 to T (float, double or int64_t).
template <typename T>
struct Array {
  std::vector<hsize_t> dims;  // empty for a scalar
  std::vector<T> values;      // row-major
  hsize_t rows() const { return dims.empty() ? 1 : dims[0]; }
  // Product of the dimensions after the first (1 for rank <= 1).
  hsize_t row_width() const;
};

// Reads loc/name; Error "<source>: <name>: ..." if missing, not a dataset, or not numeric
// (integer, float, or for bools an enum over an integer).
template <typename T>
Array<T> read_numeric(const H5::Group& loc, const std::string& name, std::string_view source);

// Reads a bool-like rank-1 dataset (h5py enum over int8, int8, uint8, any integer or float) and
// requires every value to be 0 or 1.
std::vector<uint8_t> read_bools(const H5::Group& loc, const std::string& name,
                                std::string_view source);

// Reads a scalar string dataset or attribute (fixed-length, as np.string_, or variable-length).
std::string read_string(const H5::Group& loc, const std::string& name, std::string_view source);
std::string read_string_attr(const H5::H5Object& obj, const std::string& name,
                             std::string_view source);
int64_t read_int_attr(const H5::H5Object& obj, const std::string& name, std::string_view source);

// Files and groups as batchirl creates them: no object time tracking (HDF5 would stamp every
// object header with its creation time, so identical runs would differ in bytes). create_file
// keeps the given property list's other settings (e.g. Minari's link creation order).
H5::FileCreatPropList file_create_props();
H5::H5File create_file(const std::filesystem::path& path,
                       const H5::FileCreatPropList& fcpl = file_create_props());
H5::Group create_group(H5::Group& loc, const std::string& name);

// Every non-empty array batchirl writes is chunked with a Fletcher32 checksum, which HDF5 checks
// on every read: a flipped byte in the data is an Error, not a silently different number.
struct WriteOptions {
  bool gzip = false;       // deflate level 4 (D4RL's writers compress)
  bool resizable = false;  // maxshape=(None, ...) as Minari's writer creates them
};

// Writes a row-major array of the given dims (rank 1 or 2) as float32, float64 or int64.
void write_floats(H5::Group& loc, const std::string& name, const float* data,
                  const std::vector<hsize_t>& dims, const WriteOptions& opt);
void write_doubles(H5::Group& loc, const std::string& name, const double* data,
                   const std::vector<hsize_t>& dims, const WriteOptions& opt);
void write_int64s(H5::Group& loc, const std::string& name, const int64_t* data,
                  const std::vector<hsize_t>& dims, const WriteOptions& opt);
// h5py's bool: enum over int8 {FALSE=0, TRUE=1}.
void write_bools(H5::Group& loc, const std::string& name, const std::vector<uint8_t>& values,
                 const WriteOptions& opt);
// Scalar fixed-length ASCII string (np.string_), scalar int32, int64 attribute.
void write_string(H5::Group& loc, const std::string& name, const std::string& value);
void write_int32_scalar(H5::Group& loc, const std::string& name, int32_t value);
void write_int64_attr(H5::H5Object& obj, const std::string& name, int64_t value);

}  // namespace batchirl::h5
