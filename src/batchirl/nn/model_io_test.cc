#include "batchirl/nn/model_io.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "batchirl/core/error.h"

namespace batchirl::nn {
namespace {

namespace fs = std::filesystem;

Architecture tril_arch() {
  Architecture arch;
  arch.input_dim = 4;
  arch.parts.push_back({"trunk", "", 0, {{16, Activation::kTanh}, {8, Activation::kTanh}}});
  arch.parts.push_back(mlp_part("action", {}, 3, Activation::kTanh, 0.01, "trunk"));
  arch.parts.push_back(mlp_part("transition", {6}, 4, Activation::kRelu, 0.01, "trunk", 3));
  arch.vectors.push_back({"log_std", 4, 0.0});
  return arch;
}

class NnModelIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("batchirl_nn_io_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  template <typename T>
  Network<T> trained_like(uint64_t seed) {
    Network<T> net(tril_arch(), seed);
    Pcg64 rng(seed + 1);
    for (Eigen::Index i = 0; i < net.num_params(); ++i)
      net.params()[i] += static_cast<T>(0.05 * rng.normal());  // nonzero biases and log-std
    return net;
  }

  ModelExtras extras() const {
    ModelExtras e;
    Normalizer n;
    n.mean = Eigen::Vector4d(0.1, -0.2, 0.3, 0.0);
    n.std = Eigen::Vector4d(1.5, 0.5, 2.0, 1.0);
    n.clip = 5.0;
    e.normalizer = n;
    e.metadata = R"({"trained_by":"test"})";
    return e;
  }

  fs::path saved_model() {
    fs::path path = dir_ / "model.h5";
    save_model(path, trained_like<float>(5), extras());
    return path;
  }

  static void expect_load_error(const fs::path& path, const std::string& field) {
    try {
      load_model<float>(path);
      ADD_FAILURE() << "no error for " << field;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(field), std::string::npos) << msg;
    }
  }

  fs::path dir_;
};

template <typename T>
void expect_round_trip(const fs::path& path, Network<T>& net, const ModelExtras& extras) {
  save_model(path, net, extras);
  LoadedModel<T> loaded = load_model<T>(path);
  EXPECT_EQ(loaded.network.architecture(), net.architecture());
  ASSERT_EQ(loaded.network.num_params(), net.num_params());
  EXPECT_EQ(std::memcmp(loaded.network.params().data(), net.params().data(),
                        sizeof(T) * net.num_params()),
            0);
  EXPECT_EQ(loaded.extras.metadata, extras.metadata);
  ASSERT_TRUE(loaded.extras.normalizer.has_value());
  EXPECT_EQ(loaded.extras.normalizer->mean, extras.normalizer->mean);
  EXPECT_EQ(loaded.extras.normalizer->std, extras.normalizer->std);
  EXPECT_EQ(loaded.extras.normalizer->clip, extras.normalizer->clip);
  RowMatrix<T> x = RowMatrix<T>::Random(7, 4);
  RowMatrix<T> onehot = RowMatrix<T>::Zero(7, 3);
  for (int b = 0; b < 7; ++b) onehot(b, b % 3) = 1;
  for (Network<T>* n : {&net, &loaded.network}) n->forward(0, x);
  EXPECT_EQ(loaded.network.forward(1, loaded.network.output(0)), net.forward(1, net.output(0)));
  EXPECT_EQ(loaded.network.forward(2, loaded.network.output(0), onehot),
            net.forward(2, net.output(0), onehot));
}

TEST_F(NnModelIoTest, SaveLoadIsBitIdenticalFloatAndDouble) {
  Network<float> f = trained_like<float>(3);
  expect_round_trip(dir_ / "f.h5", f, extras());
  Network<double> d = trained_like<double>(4);
  expect_round_trip(dir_ / "sub" / "d.h5", d, extras());  // creates the directory
  for (const auto& entry : fs::recursive_directory_iterator(dir_))
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
}

TEST_F(NnModelIoTest, NoNormalizerNoMetadata) {
  fs::path path = dir_ / "plain.h5";
  Network<float> net = trained_like<float>(1);
  save_model(path, net);
  LoadedModel<float> m = load_model<float>(path);
  EXPECT_FALSE(m.extras.normalizer.has_value());
  EXPECT_EQ(m.extras.metadata, "");
  EXPECT_EQ(m.network.params(), net.params());
}

TEST_F(NnModelIoTest, NormalizerClips) {
  Normalizer n{Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(2.0, 0.1), 5.0};
  RowMatrix<float> x(1, 2);
  x << 3.0f, 1.0f;
  n.apply(x);
  EXPECT_EQ(x(0, 0), 1.0f);
  EXPECT_EQ(x(0, 1), 5.0f);  // 10 clipped
}

TEST_F(NnModelIoTest, RejectsMissingTruncatedAndGarbageFiles) {
  expect_load_error(dir_ / "absent.h5", "no such model file");
  fs::path good = saved_model();
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    bytes = ss.str();
  }
  fs::path truncated = dir_ / "truncated.h5";
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expect_load_error(truncated, "not a readable HDF5 file");
  fs::path garbage = dir_ / "garbage.h5";
  std::ofstream(garbage, std::ios::binary) << "this is not an HDF5 file\n";
  expect_load_error(garbage, "not a readable HDF5 file");
}

// Each tamper opens the saved file read-write and breaks one thing.
TEST_F(NnModelIoTest, RejectsWrongHeaderFields) {
  auto set_string = [](H5::H5File& f, const char* name, const std::string& value) {
    f.removeAttr(name);
    H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
    f.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
  };
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    f.removeAttr("format_version");
    const int64_t two = 2;
    f.createAttribute("format_version", H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_INT64, &two);
    f.close();
    expect_load_error(p, "format_version 2");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    set_string(f, "format", "something-else");
    f.close();
    expect_load_error(p, "format");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    set_string(f, "architecture", "{\"input_dim\": 4, \"parts\": [");
    f.close();
    expect_load_error(p, "architecture");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    set_string(
        f, "architecture",
        R"({"input_dim":4,"parts":[{"name":"q","layers":[{"out":3,"activation":"softsign"}]}]})");
    f.close();
    expect_load_error(p, "architecture.parts[0].layers[0]: unknown activation");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    f.removeAttr("architecture");
    f.close();
    expect_load_error(p, "\"architecture\" is missing");
  }
}

TEST_F(NnModelIoTest, RejectsMissingWrongShapeAndNonFiniteDatasets) {
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    H5Ldelete(f.getId(), "parts/action/layers/0/b", H5P_DEFAULT);
    f.close();
    expect_load_error(p, "parts/action/layers/0/b: dataset is missing");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    H5Ldelete(f.getId(), "parts/trunk/layers/1/W", H5P_DEFAULT);
    hsize_t dims[2] = {8, 16};  // transposed
    std::vector<float> zeros(128, 0.0f);
    f.createDataSet("parts/trunk/layers/1/W", H5::PredType::IEEE_F32LE, H5::DataSpace(2, dims))
        .write(zeros.data(), H5::PredType::NATIVE_FLOAT);
    f.close();
    expect_load_error(p, "parts/trunk/layers/1/W: shape [8,16] but the architecture needs [16,8]");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    H5::DataSet ds = f.openDataSet("parts/transition/layers/0/W");
    std::vector<float> values(11 * 6, 0.1f);
    values[7] = std::numeric_limits<float>::quiet_NaN();
    ds.write(values.data(), H5::PredType::NATIVE_FLOAT);
    f.close();
    expect_load_error(p, "parts/transition/layers/0/W: entry 7 is not finite");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    H5Ldelete(f.getId(), "vectors/log_std", H5P_DEFAULT);
    f.close();
    expect_load_error(p, "vectors/log_std");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    H5::DataSet ds = f.openDataSet("normalizer/std");
    const double bad_std[4] = {1, 0, 1, 1};
    ds.write(bad_std, H5::PredType::NATIVE_DOUBLE);
    f.close();
    expect_load_error(p, "normalizer/std");
  }
  {
    fs::path p = saved_model();
    H5::H5File f(p.string(), H5F_ACC_RDWR);
    H5::Group g = f.createGroup("parts/action/layers/1");
    hsize_t dims[2] = {3, 3};
    std::vector<float> zeros(9, 0.0f);
    g.createDataSet("W", H5::PredType::IEEE_F32LE, H5::DataSpace(2, dims))
        .write(zeros.data(), H5::PredType::NATIVE_FLOAT);
    f.close();
    expect_load_error(p, "more layers");
  }
}

TEST_F(NnModelIoTest, NumpyForwardMatchesCpp) {
  const char* python = "/usr/bin/python3";
  if (!fs::exists(python) ||
      std::system("/usr/bin/python3 -c 'import h5py, numpy' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with numpy + h5py is not available";
  const fs::path script =
      fs::path(BATCHIRL_TEST_DATA) / ".." / ".." / "scripts" / "batchirl_policy.py";
  ASSERT_TRUE(fs::exists(script)) << script;
  const ModelExtras ex = extras();
  RowMatrix<double> obs(6, 4), onehot = RowMatrix<double>::Zero(6, 3);
  Pcg64 rng(17);
  for (int b = 0; b < 6; ++b) {
    for (int d = 0; d < 4; ++d) obs(b, d) = 3.0 * rng.normal();
    onehot(b, (b * 2) % 3) = 1;
  }
  obs(0, 1) = 40.0;  // exercises the clip at ±5
  {
    std::ofstream in(dir_ / "obs.txt"), extra(dir_ / "extra.txt");
    in.precision(17);
    extra.precision(17);
    for (int b = 0; b < 6; ++b) {
      for (int d = 0; d < 4; ++d) in << obs(b, d) << (d == 3 ? '\n' : ' ');
      for (int d = 0; d < 3; ++d) extra << onehot(b, d) << (d == 2 ? '\n' : ' ');
    }
  }
  auto run = [&](const fs::path& model, const std::string& args) {
    const fs::path out = dir_ / "out.txt";
    const std::string cmd = std::string(python) + " " + script.string() + " " + model.string() +
                            " --input " + (dir_ / "obs.txt").string() + " " + args + " > " +
                            out.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream in(out);
    std::vector<double> values;
    for (double v; in >> v;) values.push_back(v);
    return values;
  };
  auto compare = [&]<typename T>(Network<T>& net, const fs::path& path, double tol) {
    save_model(path, net, ex);
    RowMatrix<T> x = obs.cast<T>();
    ex.normalizer->apply(x);
    RowMatrix<T> oh = onehot.cast<T>();
    const RowMatrix<T> action = net.forward_from_input(net.part("action"), x);
    const RowMatrix<T> phi = net.output(net.part("trunk"));
    const RowMatrix<T> trans = net.forward(net.part("transition"), phi, oh);
    for (auto [part, expected, args] :
         {std::tuple{"trunk", &phi, std::string("--part trunk")},
          std::tuple{"action", &action, std::string("--part action")},
          std::tuple{"transition", &trans,
                     "--part transition --extra " + (dir_ / "extra.txt").string()}}) {
      std::vector<double> got = run(path, args);
      ASSERT_EQ(static_cast<Eigen::Index>(got.size()), expected->size()) << part;
      for (Eigen::Index i = 0; i < expected->size(); ++i)
        EXPECT_NEAR(got[i], static_cast<double>(expected->data()[i]), tol) << part << " " << i;
    }
  };
  Network<float> f = trained_like<float>(8);
  compare(f, dir_ / "f.h5", 2e-6);
  Network<double> d = trained_like<double>(8);
  compare(d, dir_ / "d.h5", 1e-13);
}

}  // namespace
}  // namespace batchirl::nn
