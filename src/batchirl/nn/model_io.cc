#include "batchirl/nn/model_io.h"

#include <H5Cpp.h>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"

namespace batchirl::nn {
namespace {

template <typename T>
const H5::PredType& file_type() {
  return std::is_same_v<T, float> ? H5::PredType::IEEE_F32LE : H5::PredType::IEEE_F64LE;
}

template <typename T>
const H5::PredType& mem_type() {
  return std::is_same_v<T, float> ? H5::PredType::NATIVE_FLOAT : H5::PredType::NATIVE_DOUBLE;
}

void write_string_attr(H5::H5Object& obj, const char* name, const std::string& value) {
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  type.setCset(H5T_CSET_UTF8);
  H5::Attribute attr = obj.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  attr.write(type, value);
}

// No object time tracking (identical models are identical bytes) and a Fletcher32 checksum on
// every array, which HDF5 verifies on read: a flipped byte in a weight is an Error. One chunk
// per array (at most 2^27 parameters, nn/architecture.h's cap, fit HDF5's 4 GiB chunk limit).
template <typename T>
void write_dataset(H5::Group& group, const char* name, const T* data, std::vector<hsize_t> dims,
                   const H5::PredType& ftype, const H5::PredType& mtype) {
  H5::DataSpace space(static_cast<int>(dims.size()), dims.data());
  H5::DSetCreatPropList props;
  H5Pset_obj_track_times(props.getId(), false);
  if (std::find(dims.begin(), dims.end(), hsize_t{0}) == dims.end()) {
    props.setChunk(static_cast<int>(dims.size()), dims.data());
    props.setFletcher32();
  }
  H5::DataSet ds = group.createDataSet(name, ftype, space, props);
  ds.write(data, mtype);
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

// Reading: every check throws Error("<file>: <field>: ...").
class Reader {
 public:
  explicit Reader(const std::filesystem::path& path) : path_(path.string()) {
    require(std::filesystem::is_regular_file(path), "{}: no such model file", path_);
    try {
      file_.openFile(path_, H5F_ACC_RDONLY);
    } catch (const H5::Exception&) {
      fail("{}: not a readable HDF5 file (truncated or not a model?)", path_);
    }
  }

  const std::string& path() const { return path_; }
  H5::H5File& file() { return file_; }

  bool exists(const std::string& name) {
    // H5Lexists needs every intermediate link to exist, so walk the path one component at a time.
    std::string prefix;
    std::size_t start = 0;
    while (start <= name.size()) {
      std::size_t end = name.find('/', start);
      if (end == std::string::npos) end = name.size();
      if (!prefix.empty()) prefix += '/';
      prefix.append(name, start, end - start);
      if (H5Lexists(file_.getId(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
      start = end + 1;
    }
    return true;
  }

  std::string string_attr(const char* name, bool optional = false) {
    if (!file_.attrExists(name)) {
      if (optional) return "";
      fail("{}: root attribute \"{}\" is missing", path_, name);
    }
    H5::Attribute attr = file_.openAttribute(name);
    require(attr.getTypeClass() == H5T_STRING, "{}: root attribute \"{}\" is not a string", path_,
            name);
    std::string value;
    attr.read(attr.getStrType(), value);
    return value;
  }

  int64_t int_attr(const char* name) {
    require(file_.attrExists(name), "{}: root attribute \"{}\" is missing", path_, name);
    H5::Attribute attr = file_.openAttribute(name);
    require(attr.getTypeClass() == H5T_INTEGER && attr.getSpace().getSimpleExtentNpoints() == 1,
            "{}: root attribute \"{}\" is not an integer", path_, name);
    int64_t value = 0;
    attr.read(H5::PredType::NATIVE_INT64, &value);
    return value;
  }

  // Reads a float dataset of exactly `dims` into out (n = product of dims) as scalar type T.
  template <typename T>
  void dataset(const std::string& name, std::vector<hsize_t> dims, T* out) {
    require(exists(name), "{}: {}: dataset is missing", path_, name);
    H5::DataSet ds = file_.openDataSet(name);
    require(ds.getTypeClass() == H5T_FLOAT, "{}: {}: expected floating-point values", path_, name);
    H5::DataSpace space = ds.getSpace();
    const int rank = space.getSimpleExtentNdims();
    std::vector<hsize_t> got(std::max(rank, 0));
    if (rank > 0) space.getSimpleExtentDims(got.data());
    require(got == dims, "{}: {}: shape {} but the architecture needs {}", path_, name,
            shape_string(got), shape_string(dims));
    ds.read(out, mem_type<T>());
    hsize_t n = 1;
    for (hsize_t d : dims) n *= d;
    for (hsize_t i = 0; i < n; ++i)
      require(std::isfinite(out[i]), "{}: {}: entry {} is not finite", path_, name, i);
  }

 private:
  static std::string shape_string(const std::vector<hsize_t>& dims) {
    std::string s = "[";
    for (std::size_t i = 0; i < dims.size(); ++i) {
      if (i) s += ',';
      s += std::to_string(dims[i]);
    }
    return s + "]";
  }

  std::string path_;
  H5::H5File file_;
};

std::string layer_path(const std::string& part, int layer, const char* what) {
  return fmt::format("parts/{}/layers/{}/{}", part, layer, what);
}

}  // namespace

template <typename T>
void Normalizer::apply(RowMatrix<T>& x) const {
  require(mean.size() == x.cols() && std.size() == x.cols(),
          "normalizer: {} columns but mean/std have {}/{} entries", x.cols(), mean.size(),
          std.size());
  const T c = static_cast<T>(clip);
  for (Eigen::Index d = 0; d < x.cols(); ++d) {
    const T m = static_cast<T>(mean[d]), s = static_cast<T>(std[d]);
    for (Eigen::Index b = 0; b < x.rows(); ++b) {
      T v = (x(b, d) - m) / s;
      if (clip > 0) v = std::min(std::max(v, -c), c);
      x(b, d) = v;
    }
  }
}

template <typename T>
void save_model(const std::filesystem::path& path, const Network<T>& network,
                const ModelExtras& extras) {
  const Architecture& arch = network.architecture();
  if (extras.normalizer) {
    const Normalizer& n = *extras.normalizer;
    require(n.mean.size() == arch.input_dim && n.std.size() == arch.input_dim,
            "{}: normalizer has {}/{} entries for input_dim {}", path.string(), n.mean.size(),
            n.std.size(), arch.input_dim);
  }
  H5::Exception::dontPrint();
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    try {
      H5::FileCreatPropList fcpl;
      H5Pset_obj_track_times(fcpl.getId(), false);
      // Object headers of format 2 carry checksums of their own; readable by HDF5 1.8 and later.
      H5::FileAccPropList fapl;
      H5Pset_libver_bounds(fapl.getId(), H5F_LIBVER_V18, H5F_LIBVER_V18);
      H5::H5File file(tmp.string(), H5F_ACC_TRUNC, fcpl, fapl);
      write_string_attr(file, "format", kModelFormat);
      {
        H5::Attribute attr = file.createAttribute("format_version", H5::PredType::STD_I64LE,
                                                  H5::DataSpace(H5S_SCALAR));
        const int64_t version = kModelFormatVersion;
        attr.write(H5::PredType::NATIVE_INT64, &version);
      }
      write_string_attr(file, "architecture", to_json(arch).dump());
      write_string_attr(file, "scalar", std::is_same_v<T, float> ? "float32" : "float64");
      write_string_attr(file, "metadata", extras.metadata);
      H5::Group parts = create_group(file, "parts");
      for (int p = 0; p < network.num_parts(); ++p) {
        H5::Group part = create_group(parts, arch.parts[p].name);
        H5::Group layers = create_group(part, "layers");
        for (int l = 0; l < network.num_layers(p); ++l) {
          H5::Group layer = create_group(layers, std::to_string(l));
          auto w = network.weight(p, l);  // row-major in × out: the dataset's own order
          write_dataset(layer, "W", w.data(),
                        {static_cast<hsize_t>(w.rows()), static_cast<hsize_t>(w.cols())},
                        file_type<T>(), mem_type<T>());
          auto b = network.bias(p, l);
          write_dataset(layer, "b", b.data(), {static_cast<hsize_t>(b.size())}, file_type<T>(),
                        mem_type<T>());
        }
      }
      H5::Group vectors = create_group(file, "vectors");
      for (const VectorSpec& v : arch.vectors) {
        auto values = network.vector(v.name);
        write_dataset(vectors, v.name.c_str(), values.data(), {static_cast<hsize_t>(v.size)},
                      file_type<T>(), mem_type<T>());
      }
      if (extras.normalizer) {
        H5::Group norm = create_group(file, "normalizer");
        const Normalizer& n = *extras.normalizer;
        const hsize_t d = static_cast<hsize_t>(arch.input_dim);
        write_dataset(norm, "mean", n.mean.data(), {d}, H5::PredType::IEEE_F64LE,
                      H5::PredType::NATIVE_DOUBLE);
        write_dataset(norm, "std", n.std.data(), {d}, H5::PredType::IEEE_F64LE,
                      H5::PredType::NATIVE_DOUBLE);
        H5::Attribute clip =
            norm.createAttribute("clip", H5::PredType::IEEE_F64LE, H5::DataSpace(H5S_SCALAR));
        clip.write(H5::PredType::NATIVE_DOUBLE, &n.clip);
      }
      file.close();
    } catch (const H5::Exception& e) {
      fail("{}: cannot write model: {}", path.string(), e.getDetailMsg());
    }
  });
}

template <typename T>
LoadedModel<T> load_model(const std::filesystem::path& path) {
  H5::Exception::dontPrint();
  std::string field = "(file)";
  try {
    Reader r(path);
    const std::string& p = r.path();
    field = "format";
    const std::string format = r.string_attr("format");
    require(format == kModelFormat, "{}: format is \"{}\", expected \"{}\"", p, format,
            kModelFormat);
    field = "format_version";
    const int64_t version = r.int_attr("format_version");
    require(version == kModelFormatVersion, "{}: format_version {} is not supported (expected {})",
            p, version, kModelFormatVersion);
    field = "architecture";
    const std::string arch_text = r.string_attr("architecture");
    nlohmann::json arch_json = nlohmann::json::parse(arch_text, nullptr, false);
    require(!arch_json.is_discarded(), "{}: architecture attribute is not valid JSON", p);
    const Architecture arch = architecture_from_json(arch_json, p + ": architecture");
    field = "scalar";
    const std::string scalar = r.string_attr("scalar", /*optional=*/true);
    require(scalar.empty() || scalar == "float32" || scalar == "float64",
            "{}: scalar: \"{}\" is not supported (expected float32 or float64)", p, scalar);
    LoadedModel<T> model{Network<T>(arch), {}};
    Network<T>& net = model.network;
    for (int part = 0; part < net.num_parts(); ++part) {
      const std::string& name = arch.parts[part].name;
      // Extra layers in the file would mean it does not match its own architecture.
      field = fmt::format("parts/{}/layers", name);
      require(!r.exists(layer_path(name, net.num_layers(part), "W")),
              "{}: parts/{}: more layers than the architecture's {}", p, name,
              net.num_layers(part));
      for (int l = 0; l < net.num_layers(part); ++l) {
        auto w = net.weight(part, l);
        field = layer_path(name, l, "W");
        r.dataset(field, {static_cast<hsize_t>(w.rows()), static_cast<hsize_t>(w.cols())},
                  w.data());
        auto b = net.bias(part, l);
        field = layer_path(name, l, "b");
        r.dataset(field, {static_cast<hsize_t>(b.size())}, b.data());
      }
    }
    for (const VectorSpec& v : arch.vectors) {
      field = "vectors/" + v.name;
      r.dataset(field, {static_cast<hsize_t>(v.size)}, net.vector(v.name).data());
    }
    field = "metadata";
    model.extras.metadata = r.string_attr("metadata", /*optional=*/true);
    if (r.exists("normalizer")) {
      Normalizer n;
      const hsize_t d = static_cast<hsize_t>(arch.input_dim);
      n.mean.resize(arch.input_dim);
      n.std.resize(arch.input_dim);
      field = "normalizer/mean";
      r.dataset(field, {d}, n.mean.data());
      field = "normalizer/std";
      r.dataset(field, {d}, n.std.data());
      require((n.std.array() > 0).all(), "{}: normalizer/std: entries must be positive", p);
      field = "normalizer/clip";
      H5::Group g = r.file().openGroup("normalizer");
      if (g.attrExists("clip")) {
        H5::Attribute clip = g.openAttribute("clip");
        require(clip.getTypeClass() == H5T_FLOAT, "{}: normalizer/clip: not a number", p);
        clip.read(H5::PredType::NATIVE_DOUBLE, &n.clip);
        require(std::isfinite(n.clip) && n.clip >= 0, "{}: normalizer/clip: must be >= 0", p);
      }
      model.extras.normalizer = std::move(n);
    }
    return model;
  } catch (const H5::Exception& e) {
    fail("{}: {}: unreadable: corrupt data or a checksum mismatch ({})", path.string(), field,
         e.getDetailMsg());
  }
}

template void Normalizer::apply<float>(RowMatrix<float>&) const;
template void Normalizer::apply<double>(RowMatrix<double>&) const;
template void save_model<float>(const std::filesystem::path&, const Network<float>&,
                                const ModelExtras&);
template void save_model<double>(const std::filesystem::path&, const Network<double>&,
                                 const ModelExtras&);
template LoadedModel<float> load_model<float>(const std::filesystem::path&);
template LoadedModel<double> load_model<double>(const std::filesystem::path&);

Normalizer make_normalizer(const std::vector<double>& mean, const std::vector<double>& std,
                           double clip) {
  require(mean.size() == std.size(), "normalizer: {} means but {} standard deviations", mean.size(),
          std.size());
  Normalizer n;
  n.mean = Eigen::Map<const Eigen::VectorXd>(mean.data(), static_cast<Eigen::Index>(mean.size()));
  n.std = Eigen::Map<const Eigen::VectorXd>(std.data(), static_cast<Eigen::Index>(std.size()));
  n.clip = clip;
  return n;
}

}  // namespace batchirl::nn
