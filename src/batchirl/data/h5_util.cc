#include "batchirl/data/h5_util.h"

#include <algorithm>
#include <system_error>

#include "batchirl/core/error.h"
#include "batchirl/core/limits.h"

namespace batchirl::h5 {

namespace {

std::string detail(const H5::Exception& e) {
  std::string msg = e.getDetailMsg();
  return msg.empty() ? std::string(e.getFuncName()) : msg;
}

std::string shape_text(const std::vector<hsize_t>& dims) {
  std::string s = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + ")";
}

template <typename T>
const H5::PredType& native_type();
template <>
const H5::PredType& native_type<float>() {
  return H5::PredType::NATIVE_FLOAT;
}
template <>
const H5::PredType& native_type<double>() {
  return H5::PredType::NATIVE_DOUBLE;
}
template <>
const H5::PredType& native_type<int64_t>() {
  return H5::PredType::NATIVE_INT64;
}

H5::DataSet open_dataset(const H5::Group& loc, const std::string& name, std::string_view source) {
  require(exists(loc, name), "{}: missing dataset '{}'", source, name);
  require(is_dataset(loc, name), "{}: '{}' is not a dataset", source, name);
  try {
    return loc.openDataSet(name);
  } catch (const H5::Exception& e) {
    fail("{}: cannot open dataset '{}' (corrupt object header?): {}", source, name, detail(e));
  }
}

std::vector<hsize_t> dims_of(const H5::DataSet& ds) {
  H5::DataSpace space = ds.getSpace();
  const int rank = space.getSimpleExtentNdims();
  std::vector<hsize_t> dims(rank);
  if (rank > 0) space.getSimpleExtentDims(dims.data());
  return dims;
}

H5::DSetCreatPropList untimed_dataset_props() {
  H5::DSetCreatPropList props;
  H5Pset_obj_track_times(props.getId(), false);
  return props;
}

H5::DSetCreatPropList create_props(const std::vector<hsize_t>& dims, const WriteOptions& opt,
                                   std::size_t element_bytes) {
  H5::DSetCreatPropList props = untimed_dataset_props();
  // A chunk cannot be empty, so an array with a zero dimension stays contiguous (no checksum:
  // it holds no data); resizable ones get chunks of one row.
  const bool empty = std::find(dims.begin(), dims.end(), hsize_t{0}) != dims.end();
  if (dims.empty() || (empty && !opt.resizable)) return props;
  // Chunks of about 1 MiB of whole rows (at least one row).
  std::vector<hsize_t> chunk = dims;
  hsize_t row_bytes = element_bytes;
  for (std::size_t i = 1; i < dims.size(); ++i) row_bytes *= std::max<hsize_t>(dims[i], 1);
  const hsize_t rows = std::max<hsize_t>(1, (hsize_t{1} << 20) / row_bytes);
  chunk[0] = std::max<hsize_t>(1, std::min(dims[0], rows));
  for (std::size_t i = 1; i < chunk.size(); ++i) chunk[i] = std::max<hsize_t>(chunk[i], 1);
  props.setChunk(static_cast<int>(chunk.size()), chunk.data());
  props.setFletcher32();
  if (opt.gzip) props.setDeflate(4);
  return props;
}

void write_raw(H5::Group& loc, const std::string& name, const void* data,
               const std::vector<hsize_t>& dims, const H5::DataType& file_type,
               const H5::DataType& mem_type, const WriteOptions& opt) {
  std::vector<hsize_t> maxdims = dims;
  if (opt.resizable) maxdims[0] = H5S_UNLIMITED;
  H5::DataSpace space(static_cast<int>(dims.size()), dims.data(), maxdims.data());
  H5::DataSet ds =
      loc.createDataSet(name, file_type, space, create_props(dims, opt, file_type.getSize()));
  ds.write(data, mem_type);
}

H5::EnumType bool_enum() {
  H5::EnumType t(H5::PredType::NATIVE_INT8);
  int8_t v = 0;
  t.insert("FALSE", &v);
  v = 1;
  t.insert("TRUE", &v);
  return t;
}

}  // namespace

void quiet() { H5::Exception::dontPrint(); }

void fail_corrupt(std::string_view source, const H5::Exception& e) {
  fail("{}: corrupt HDF5 file: {}", source, detail(e));
}

H5::FileCreatPropList file_create_props() {
  H5::FileCreatPropList fcpl;
  H5Pset_obj_track_times(fcpl.getId(), false);  // the root group's header
  return fcpl;
}

H5::H5File create_file(const std::filesystem::path& path, const H5::FileCreatPropList& fcpl) {
  H5Pset_obj_track_times(fcpl.getId(), false);
  // Object headers of format 2 carry checksums of their own, so the metadata is checked on read
  // as the data is; the upper bound keeps the files readable by HDF5 1.8 (and any h5py).
  H5::FileAccPropList fapl;
  H5Pset_libver_bounds(fapl.getId(), H5F_LIBVER_V18, H5F_LIBVER_V18);
  return H5::H5File(path.string(), H5F_ACC_TRUNC, fcpl, fapl);
}

H5::Group create_group(H5::Group& loc, const std::string& name) {
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  const hid_t id = H5Gcreate2(loc.getId(), name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (id < 0) throw H5::GroupIException("create_group", "cannot create group " + name);
  H5::Group g(id);
  H5Gclose(id);  // H5::Group(id) took its own reference
  return g;
}

H5::H5File open_for_reading(const std::filesystem::path& path) {
  quiet();
  std::error_code ec;
  require(std::filesystem::is_regular_file(path, ec), "{}: no such file", path.string());
  bool ok = false;
  try {
    ok = H5::H5File::isHdf5(path.string());
  } catch (const H5::Exception&) {
    ok = false;
  }
  require(ok, "{}: not an HDF5 file", path.string());
  try {
    return H5::H5File(path.string(), H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    fail("{}: cannot open HDF5 file: {}", path.string(), detail(e));
  }
}

bool exists(const H5::Group& loc, const std::string& path) {
  // H5Lexists fails (rather than returning false) if an intermediate group is missing, so walk it.
  std::size_t pos = 0;
  while (true) {
    const std::size_t slash = path.find('/', pos);
    const std::string prefix = path.substr(0, slash);
    if (H5Lexists(loc.getId(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) return true;
    if (!is_group(loc, prefix)) return false;
    pos = slash + 1;
  }
}

bool is_dataset(const H5::Group& loc, const std::string& path) {
  try {
    return loc.childObjType(path) == H5O_TYPE_DATASET;
  } catch (const H5::Exception&) {
    return false;
  }
}

bool is_group(const H5::Group& loc, const std::string& path) {
  try {
    return loc.childObjType(path) == H5O_TYPE_GROUP;
  } catch (const H5::Exception&) {
    return false;
  }
}

template <typename T>
hsize_t Array<T>::row_width() const {
  hsize_t w = 1;
  for (std::size_t i = 1; i < dims.size(); ++i) w *= dims[i];
  return w;
}

template <typename T>
Array<T> read_numeric(const H5::Group& loc, const std::string& name, std::string_view source) {
  H5::DataSet ds = open_dataset(loc, name, source);
  try {
    const H5T_class_t cls = ds.getTypeClass();
    require(cls == H5T_INTEGER || cls == H5T_FLOAT || cls == H5T_ENUM,
            "{}: '{}' is not numeric (HDF5 type class {})", source, name, static_cast<int>(cls));
    Array<T> out;
    out.dims = dims_of(ds);
    // Sizes a file declares are checked before anything of that size is allocated: against the
    // caps (core/limits.h) and against what the file really stores.
    hsize_t count = 1;
    for (std::size_t i = 0; i < out.dims.size(); ++i) {
      const hsize_t d = out.dims[i];
      const int64_t cap = i == 0 ? limits::kMaxTransitions : limits::kMaxObsDim;
      require(d <= static_cast<hsize_t>(cap), "{}: '{}': dimension {} is {}, over the cap of {}",
              source, name, i, d, cap);
      count *= d;  // no overflow: each factor is capped and the product is checked as it grows
      require(count <= static_cast<hsize_t>(limits::kMaxArrayValues),
              "{}: '{}': shape {} is over the cap of {} values per array", source, name,
              shape_text(out.dims), limits::kMaxArrayValues);
    }
    const hsize_t declared_bytes = count * ds.getDataType().getSize();
    const hsize_t stored = ds.getStorageSize();
    const bool filtered = ds.getCreatePlist().getNfilters() > 0;
    // Unfiltered data is stored in full; compression (deflate tops out near 1000:1) cannot
    // explain a file that stores less than 1/65536 of what it declares.
    require(filtered ? declared_bytes / 65536 <= stored : declared_bytes <= stored,
            "{}: '{}': declares shape {} ({} bytes) but the file stores only {} bytes", source,
            name, shape_text(out.dims), declared_bytes, stored);
    out.values.resize(count);
    if (count > 0) ds.read(out.values.data(), native_type<T>());
    return out;
  } catch (const H5::Exception& e) {
    fail("{}: cannot read '{}' (corrupt data or a checksum mismatch?): {}", source, name,
         detail(e));
  }
}

template struct Array<float>;
template struct Array<double>;
template struct Array<int64_t>;
template Array<float> read_numeric<float>(const H5::Group&, const std::string&, std::string_view);
template Array<double> read_numeric<double>(const H5::Group&, const std::string&, std::string_view);
template Array<int64_t> read_numeric<int64_t>(const H5::Group&, const std::string&,
                                              std::string_view);

std::vector<uint8_t> read_bools(const H5::Group& loc, const std::string& name,
                                std::string_view source) {
  // Doubles hold every bool-ish encoding exactly (enum/int8/uint8/int/float 0 and 1).
  Array<double> a = read_numeric<double>(loc, name, source);
  require(a.dims.size() == 1 || (a.dims.size() == 2 && a.dims[1] == 1),
          "{}: '{}' must have shape (N,), got rank {}", source, name, a.dims.size());
  std::vector<uint8_t> out(a.values.size());
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    const double v = a.values[i];
    if (v != 0.0 && v != 1.0)
      fail("{}: {} row {}: value {} is not a bool (0/1)", source, name, i, v);
    out[i] = v != 0.0 ? 1 : 0;
  }
  return out;
}

namespace {

std::string read_string_from(const H5::AbstractDs& obj, bool is_attr, std::string_view source,
                             const std::string& name) {
  try {
    require(obj.getTypeClass() == H5T_STRING, "{}: '{}' is not a string", source, name);
    H5::StrType type = obj.getStrType();
    std::string value;
    if (is_attr) {
      static_cast<const H5::Attribute&>(obj).read(type, value);
    } else {
      static_cast<const H5::DataSet&>(obj).read(value, type);
    }
    // Fixed-length strings may carry NUL padding.
    const std::size_t nul = value.find('\0');
    if (nul != std::string::npos) value.resize(nul);
    return value;
  } catch (const H5::Exception& e) {
    fail("{}: cannot read string '{}': {}", source, name, detail(e));
  }
}

}  // namespace

std::string read_string(const H5::Group& loc, const std::string& name, std::string_view source) {
  H5::DataSet ds = open_dataset(loc, name, source);
  return read_string_from(ds, false, source, name);
}

std::string read_string_attr(const H5::H5Object& obj, const std::string& name,
                             std::string_view source) {
  require(obj.attrExists(name), "{}: missing attribute '{}'", source, name);
  H5::Attribute attr = obj.openAttribute(name);
  return read_string_from(attr, true, source, name);
}

int64_t read_int_attr(const H5::H5Object& obj, const std::string& name, std::string_view source) {
  require(obj.attrExists(name), "{}: missing attribute '{}'", source, name);
  try {
    H5::Attribute attr = obj.openAttribute(name);
    require(attr.getTypeClass() == H5T_INTEGER, "{}: attribute '{}' is not an integer", source,
            name);
    require(attr.getSpace().getSimpleExtentNpoints() == 1, "{}: attribute '{}' is not a scalar",
            source, name);
    int64_t v = 0;
    attr.read(H5::PredType::NATIVE_INT64, &v);
    return v;
  } catch (const H5::Exception& e) {
    fail("{}: cannot read attribute '{}': {}", source, name, detail(e));
  }
}

void write_floats(H5::Group& loc, const std::string& name, const float* data,
                  const std::vector<hsize_t>& dims, const WriteOptions& opt) {
  write_raw(loc, name, data, dims, H5::PredType::IEEE_F32LE, H5::PredType::NATIVE_FLOAT, opt);
}

void write_doubles(H5::Group& loc, const std::string& name, const double* data,
                   const std::vector<hsize_t>& dims, const WriteOptions& opt) {
  write_raw(loc, name, data, dims, H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, opt);
}

void write_int64s(H5::Group& loc, const std::string& name, const int64_t* data,
                  const std::vector<hsize_t>& dims, const WriteOptions& opt) {
  write_raw(loc, name, data, dims, H5::PredType::STD_I64LE, H5::PredType::NATIVE_INT64, opt);
}

void write_bools(H5::Group& loc, const std::string& name, const std::vector<uint8_t>& values,
                 const WriteOptions& opt) {
  std::vector<int8_t> raw(values.begin(), values.end());
  H5::EnumType type = bool_enum();
  write_raw(loc, name, raw.data(), {static_cast<hsize_t>(raw.size())}, type, type, opt);
}

void write_string(H5::Group& loc, const std::string& name, const std::string& value) {
  // np.string_ layout: fixed length, NUL-padded, ASCII; HDF5 needs a size of at least 1.
  H5::StrType type(H5::PredType::C_S1, std::max<std::size_t>(value.size(), 1));
  type.setStrpad(H5T_STR_NULLPAD);
  H5::DataSet ds =
      loc.createDataSet(name, type, H5::DataSpace(H5S_SCALAR), untimed_dataset_props());
  std::string padded = value;
  padded.resize(std::max<std::size_t>(value.size(), 1), '\0');
  ds.write(padded.data(), type);
}

void write_int32_scalar(H5::Group& loc, const std::string& name, int32_t value) {
  H5::DataSet ds = loc.createDataSet(name, H5::PredType::STD_I32LE, H5::DataSpace(H5S_SCALAR),
                                     untimed_dataset_props());
  ds.write(&value, H5::PredType::NATIVE_INT32);
}

void write_int64_attr(H5::H5Object& obj, const std::string& name, int64_t value) {
  H5::Attribute attr =
      obj.createAttribute(name, H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR));
  attr.write(H5::PredType::NATIVE_INT64, &value);
}

}  // namespace batchirl::h5
