#include "batchirl/data/io.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "batchirl/core/error.h"
#include "batchirl/data/test_util.h"

namespace batchirl {
namespace {

namespace fs = std::filesystem;
using testing::cli;
using testing::run_command;
using testing::TempDir;

const std::string kData = BATCHIRL_TEST_DATA;
const std::string kD4rl = kData + "/datasets/d4rl_cartpole_v1_sample.hdf5";
const std::string kMinari = kData + "/datasets/minari/cartpole/sample-v0";

// Shell-quoted path (GCC 12 warns falsely about "'" + std::string, hence the append form).
std::string q(const fs::path& p) {
  std::string out = "'";
  out.append(p.string());
  out.push_back('\'');
  return out;
}

TEST(DataIo, DetectsFormats) {
  EXPECT_EQ(detect_format_for_reading(kD4rl), DatasetFormat::kD4rl);
  EXPECT_EQ(detect_format_for_reading(kMinari), DatasetFormat::kMinari);
  EXPECT_EQ(detect_format_for_reading(kMinari + "/data/main_data.hdf5"), DatasetFormat::kMinari);
  EXPECT_EQ(detect_format_for_reading(kData + "/gymnasium/CartPole-v1.csv"), DatasetFormat::kCsv);
  EXPECT_THROW(detect_format_for_reading(kData + "/nope.hdf5"), Error);
  EXPECT_THROW(detect_format_for_reading(kMinari + "/data/metadata.json"), Error);
  EXPECT_EQ(detect_format_for_writing("a/b.H5"), DatasetFormat::kD4rl);
  EXPECT_EQ(detect_format_for_writing("a/b.csv"), DatasetFormat::kCsv);
  EXPECT_EQ(detect_format_for_writing("a/cartpole-v0"), DatasetFormat::kMinari);
  EXPECT_THROW(detect_format_for_writing("a/b.json"), Error);
  EXPECT_THROW(detect_format_for_writing("a/data/main_data.hdf5"), Error);
}

TEST(DataIo, SaveAndLoadEveryFormat) {
  TempDir tmp;
  const Dataset ds = testing::toy_dataset(ActionKind::kContinuous, 3);
  for (const char* name : {"x.hdf5", "x.h5", "x.csv", "x-v3"}) {
    save_dataset(tmp / name, ds);
    testing::expect_same_dataset(load_dataset(tmp / name), ds);
  }
  // The reference CSV has state_* columns, not batchirl's layout: a clear error.
  try {
    load_dataset(kData + "/gymnasium/CartPole-v1.csv");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 1: header has no obs_0 column"), std::string::npos)
        << e.what();
  }
}

TEST(DataCli, InfoPrintsTheSummary) {
  const auto text = run_command(cli() + " data info " + q(kD4rl));
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("episodes:      20\n"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("transitions:   339\n"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("discrete, 2 actions"), std::string::npos) << text.output;
  const auto json = run_command(cli() + " data info --json " + q(kMinari));
  ASSERT_EQ(json.exit_code, 0) << json.output;
  const nlohmann::json j = nlohmann::json::parse(json.output);
  EXPECT_EQ(j["format"], "minari");
  EXPECT_EQ(j["episodes"], 20);
  EXPECT_EQ(j["transitions"], 339);
  EXPECT_EQ(j["terminated_episodes"], 20);
  EXPECT_DOUBLE_EQ(j["return_mean"].get<double>(), 339.0 / 20);
}

TEST(DataCli, ConvertChainsBackToTheSameData) {
  TempDir tmp;
  const Dataset original = load_dataset(kD4rl);
  const fs::path csv = tmp / "a.csv", minari = tmp / "cartpole-v1", d4rl = tmp / "b.hdf5";
  for (const auto& [in, out] :
       std::vector<std::pair<fs::path, fs::path>>{{kD4rl, csv}, {csv, minari}, {minari, d4rl}}) {
    const auto r = run_command(cli() + " data convert " + q(in) + " " + q(out));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  testing::expect_same_dataset(load_dataset(d4rl), original);
}

TEST(DataCli, BadInputExitsWithCode2AndWritesNothing) {
  TempDir tmp;
  testing::write_file(tmp / "bad.csv",
                      "episode,t,obs_0,action,reward,terminated,truncated,next_obs_0\n"
                      "0,0,1,1,1,0,0,1\n0,1,oops,1,1,0,0,1\n");
  const auto info = run_command(cli() + " data info " + q(tmp / "bad.csv"));
  EXPECT_EQ(info.exit_code, 2);
  EXPECT_EQ(info.output,
            "batchirl: error: " + (tmp / "bad.csv").string() +
                ": line 3 column 3 (obs_0): cannot parse as a float32 number: 'oops'\n");
  const auto r =
      run_command(cli() + " data convert " + q(tmp / "bad.csv") + " " + q(tmp / "out.hdf5"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(tmp / "out.hdf5"));
  // An existing output stays as it was.
  testing::write_file(tmp / "keep.csv", "previous contents");
  testing::write_file(tmp / "garbage.hdf5", "not hdf5 at all");
  const auto g =
      run_command(cli() + " data convert " + q(tmp / "garbage.hdf5") + " " + q(tmp / "keep.csv"));
  EXPECT_EQ(g.exit_code, 2) << g.output;
  EXPECT_NE(g.output.find("garbage.hdf5: not an HDF5 file"), std::string::npos) << g.output;
  EXPECT_EQ(testing::read_file(tmp / "keep.csv"), "previous contents");
  // A dataset Minari cannot hold: the target directory is not created.
  Dataset odd = testing::toy_dataset(ActionKind::kDiscrete, 2);
  odd.next_observations(0, 1) = 42.0f;
  save_dataset(tmp / "odd.hdf5", odd);
  const auto m =
      run_command(cli() + " data convert " + q(tmp / "odd.hdf5") + " " + q(tmp / "odd-v0"));
  EXPECT_EQ(m.exit_code, 2) << m.output;
  EXPECT_FALSE(fs::exists(tmp / "odd-v0"));
  const auto missing = run_command(cli() + " data info " + q(tmp / "none.hdf5"));
  EXPECT_EQ(missing.exit_code, 2);
  // Leftover temporaries: none.
  for (const auto& entry : fs::directory_iterator(tmp.path())) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

// Files batchirl writes open in h5py with the layout D4RL/Minari readers expect.
TEST(DataH5py, WrittenFilesHaveTheStandardLayout) {
  if (!testing::python_has_h5py()) GTEST_SKIP() << "/usr/bin/python3 has no h5py";
  TempDir tmp;
  save_dataset(tmp / "d.hdf5", testing::toy_dataset(ActionKind::kDiscrete, 4));
  save_dataset(tmp / "c.hdf5", testing::toy_dataset(ActionKind::kContinuous, 4));
  save_dataset(tmp / "m-v0", testing::toy_dataset(ActionKind::kDiscrete, 4));
  const std::string script = R"PY(
import sys, json, h5py, numpy as np
d = h5py.File(sys.argv[1], 'r')
assert d['observations'].shape == (16, 3) and d['observations'].dtype == np.float32
assert d['next_observations'].shape == (16, 3) and d['next_observations'].dtype == np.float32
assert d['actions'].shape == (16,) and d['actions'].dtype == np.float32
assert d['rewards'].shape == (16,) and d['rewards'].dtype == np.float64
assert d['terminals'].dtype == np.bool_ and d['timeouts'].dtype == np.bool_, d['terminals'].dtype
assert d['terminals'][:].sum() == 2 and d['timeouts'][:].sum() == 3
assert list(np.where(d['terminals'][:] | d['timeouts'][:])[0]) == [1, 6, 9, 15]
assert d['observations'][7, 1] == np.float32(2.0)
assert d['metadata/action_kind'][()] == b'discrete' and d['metadata/env_id'][()] == b'Toy-v0'
assert int(d['metadata/num_actions'][()]) == 3
assert list(d['actions'][:4]) == [0.0, 1.0, 1.0, 2.0]
c = h5py.File(sys.argv[2], 'r')
assert c['actions'].shape == (16, 2) and c['actions'].dtype == np.float32
m = h5py.File(sys.argv[3] + '/data/main_data.hdf5', 'r')
assert list(m.keys()) == ['episode_0', 'episode_1', 'episode_2', 'episode_3'], list(m.keys())
e = m['episode_1']
assert e.attrs['id'] == 1 and e.attrs['total_steps'] == 5
assert e['observations'].shape == (6, 3) and e['observations'].dtype == np.float32
assert e['observations'].maxshape == (None, 3)
assert e['actions'].shape == (5,) and e['actions'].dtype == np.int64
assert e['rewards'].dtype == np.float64 and e['terminations'].dtype == np.bool_
assert list(e['truncations'][:]) == [False] * 4 + [True]
meta = json.load(open(sys.argv[3] + '/data/metadata.json'))
assert meta['total_steps'] == 16 and meta['total_episodes'] == 4 and meta['data_format'] == 'hdf5'
space = json.loads(meta['observation_space'])
assert space['type'] == 'Box' and space['shape'] == [3] and space['high'][0] == float('inf')
assert json.loads(meta['action_space']) == {'type': 'Discrete', 'dtype': 'int64', 'start': 0, 'n': 3}
assert json.loads(meta['env_spec'])['id'] == 'Toy-v0'
print('ok')
)PY";
  testing::write_file(tmp / "check.py", script);
  const auto r = run_command("/usr/bin/python3 " + q(tmp / "check.py") + " " + q(tmp / "d.hdf5") +
                             " " + q(tmp / "c.hdf5") + " " + q(tmp / "m-v0"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "ok\n");
}

}  // namespace
}  // namespace batchirl
