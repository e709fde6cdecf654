#include "batchirl/data/minari_io.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/d4rl_io.h"
#include "batchirl/data/h5_util.h"
#include "batchirl/data/test_util.h"

namespace batchirl {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

const std::string kSample = std::string(BATCHIRL_TEST_DATA) + "/datasets/minari/cartpole/sample-v0";

std::string error_of(const fs::path& path) {
  try {
    read_minari(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DataMinari, SampleMatchesReferenceAndTheD4rlSample) {
  const Dataset ds = read_minari(kSample);
  EXPECT_EQ(ds.num_episodes(), 20);
  EXPECT_EQ(ds.num_transitions(), 339);
  EXPECT_EQ(ds.action_kind, ActionKind::kDiscrete);
  EXPECT_EQ(ds.num_actions, 2);
  // Episodes in numeric id order (episode_10 after episode_9), as in the reference rows.
  const std::vector<testing::RefRow> ref = testing::cartpole_v1_reference();
  std::vector<int64_t> lengths;
  for (const auto& r : ref) {
    if (r.t == 0) lengths.push_back(0);
    ++lengths.back();
  }
  EXPECT_EQ(ds.episode_lengths(), lengths);
  for (std::size_t i = 0; i < ref.size(); ++i) {
    for (int j = 0; j < 4; ++j) {
      ASSERT_EQ(ds.observations(i, j), static_cast<float>(ref[i].state[j])) << i;
      ASSERT_EQ(ds.next_observations(i, j), static_cast<float>(ref[i].next_state[j])) << i;
    }
    ASSERT_EQ(ds.actions[i], ref[i].action);
    ASSERT_EQ(ds.terminated[i], ref[i].terminated);
  }
  const Dataset d4rl =
      read_d4rl(std::string(BATCHIRL_TEST_DATA) + "/datasets/d4rl_cartpole_v1_sample.hdf5");
  testing::expect_same_dataset(ds, d4rl);
}

TEST(DataMinari, AcceptsDatasetDirDataDirOrMainFile) {
  const Dataset a = read_minari(kSample);
  testing::expect_same_dataset(read_minari(kSample + "/data"), a);
  testing::expect_same_dataset(read_minari(kSample + "/data/main_data.hdf5"), a);
  EXPECT_EQ(minari_data_dir(kSample), fs::path(kSample) / "data");
  EXPECT_NE(error_of(BATCHIRL_TEST_DATA).find("not a Minari dataset"), std::string::npos);
}

TEST(DataMinari, RoundTripIsExactAndMetadataIsComplete) {
  TempDir tmp;
  for (ActionKind kind : {ActionKind::kDiscrete, ActionKind::kContinuous}) {
    const Dataset ds = testing::toy_dataset(kind, 5);
    const fs::path dir = tmp / "toy" / "set";
    write_minari(dir, ds);
    EXPECT_TRUE(fs::exists(dir / "data" / "main_data.hdf5"));
    testing::expect_same_dataset(read_minari(dir), ds);
    const nlohmann::json meta =
        parse_json_allowing_infinity(read_text_file(dir / "data" / "metadata.json"));
    EXPECT_EQ(meta["dataset_id"], "set-v0");
    EXPECT_EQ(meta["total_episodes"], 5);
    EXPECT_EQ(meta["total_steps"], ds.num_transitions());
    EXPECT_EQ(meta["data_format"], "hdf5");
    const nlohmann::json obs_space =
        parse_json_allowing_infinity(meta["observation_space"].get<std::string>());
    EXPECT_EQ(obs_space["shape"], nlohmann::json::array({3}));
    EXPECT_TRUE(std::isinf(json_number(obs_space["high"][0])));
    EXPECT_EQ(nlohmann::json::parse(meta["env_spec"].get<std::string>())["id"], "Toy-v0");
  }
  // Leftover temp/old directories are gone.
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(tmp / "toy"))
    names.push_back(entry.path().filename());
  EXPECT_EQ(names, std::vector<std::string>{"set"});
}

TEST(DataMinari, WriterRefusesATimeIndexWithGaps) {
  TempDir tmp;
  // Chained observations (Minari could hold them) but t skips steps: the index would be lost.
  Dataset ds = testing::toy_dataset(ActionKind::kDiscrete, 2);  // lengths 2, 5
  ds.time_index = {0, 2, 0, 1, 2, 3, 4};
  try {
    write_minari(tmp / "set", ds);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((tmp / "set").string() +
                                         ": the dataset's time index skips steps"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp / "set"));
  // Spelled-out 0, 1, ... is no loss: written.
  ds.time_index = {0, 1, 0, 1, 2, 3, 4};
  write_minari(tmp / "set", ds);
  EXPECT_TRUE(read_minari(tmp / "set").time_index.empty());
}

// A Box action space keeps its bounds through metadata.json, written as Python's json.dumps
// would; without bounds the writer's bytes are what they always were (±Infinity).
TEST(DataMinari, BoxActionBoundsRoundTrip) {
  TempDir tmp;
  Dataset ds = testing::toy_dataset(ActionKind::kContinuous, 3);
  write_minari(tmp / "free", ds);
  nlohmann::json meta = nlohmann::json::parse(read_text_file(tmp / "free/data/metadata.json"));
  EXPECT_EQ(meta["action_space"],
            R"({"type": "Box", "dtype": "float32", "shape": [2], "low": [-Infinity, -Infinity], )"
            R"("high": [Infinity, Infinity]})");
  EXPECT_EQ(read_minari(tmp / "free").action_space(), ds.action_space());

  ds.set_action_space(ActionSpace::box({-1, -0.1f}, {2.5f, 1e20f}));
  write_minari(tmp / "bounded", ds);
  meta = nlohmann::json::parse(read_text_file(tmp / "bounded/data/metadata.json"));
  EXPECT_EQ(
      meta["action_space"],
      R"({"type": "Box", "dtype": "float32", "shape": [2], "low": [-1.0, -0.10000000149011612], )"
      R"("high": [2.5, 1.0000000200408773e+20]})");
  const Dataset back = read_minari(tmp / "bounded");
  EXPECT_EQ(back.action_space(), ActionSpace::box({-1, -0.1f}, {2.5f, 1e20f}));
  testing::expect_same_dataset(back, ds);

  // Bounds that do not fit the actions, or are malformed, name the metadata file.
  meta["action_space"] = R"({"type": "Box", "dtype": "float32", "shape": [3], "low": [0, 0, 0], )"
                         R"("high": [1, 1, 1]})";
  testing::write_file(tmp / "bounded/data/metadata.json", meta.dump());
  EXPECT_NE(error_of(tmp / "bounded")
                .find("metadata.json: action_space is Box(0, 1, (3,)) but episode_0/actions has "
                      "width 2"),
            std::string::npos)
      << error_of(tmp / "bounded");
  meta["action_space"] = R"({"type": "Box", "shape": [2], "low": [0, 2], "high": [1, 1]})";
  testing::write_file(tmp / "bounded/data/metadata.json", meta.dump());
  EXPECT_NE(error_of(tmp / "bounded")
                .find("metadata.json: action_space: action space: Box dimension 1: low 2 is not "
                      "<= high 1"),
            std::string::npos)
      << error_of(tmp / "bounded");
}

TEST(DataMinari, WriterReplacesOnlyMinariDirectories) {
  TempDir tmp;
  const Dataset ds = testing::toy_dataset(ActionKind::kDiscrete, 2);
  fs::create_directories(tmp / "precious");
  testing::write_file(tmp / "precious" / "notes.txt", "keep me");
  EXPECT_THROW(write_minari(tmp / "precious", ds), Error);
  EXPECT_EQ(testing::read_file(tmp / "precious" / "notes.txt"), "keep me");
  // Not representable: s' differs from the next row's s inside an episode.
  Dataset odd = ds;
  odd.next_observations(0, 0) += 1.0f;
  try {
    write_minari(tmp / "odd-v1", odd);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("episode 0 row 0: next_observations differs"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp / "odd-v1"));
  // An existing Minari dataset is replaced.
  write_minari(tmp / "set-v2", ds);
  const Dataset bigger = testing::toy_dataset(ActionKind::kDiscrete, 4);
  write_minari(tmp / "set-v2", bigger);
  testing::expect_same_dataset(read_minari(tmp / "set-v2"), bigger);
  EXPECT_EQ(
      parse_json_allowing_infinity(read_text_file(tmp / "set-v2/data/metadata.json"))["dataset_id"],
      "set-v2");
}

TEST(DataMinari, JsonWithPythonInfinity) {
  const nlohmann::json j = parse_json_allowing_infinity(
      R"({"low": [-Infinity, 1.5, NaN], "high": Infinity, "s": "Infinity \" -Infinity"})");
  EXPECT_EQ(json_number(j["low"][0]), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(json_number(j["low"][1]), 1.5);
  EXPECT_TRUE(std::isnan(json_number(j["low"][2])));
  EXPECT_EQ(json_number(j["high"]), std::numeric_limits<double>::infinity());
  EXPECT_EQ(j["s"], "Infinity \" -Infinity");  // strings untouched
  EXPECT_THROW(json_number(j["s"]), Error);
  EXPECT_THROW(parse_json_allowing_infinity("{\"a\": Infinit}"), nlohmann::json::exception);
}

// Writes a good dataset, then lets f break it with the HDF5 API or by editing metadata.json.
fs::path broken(const TempDir& tmp, const std::string& name,
                const std::function<void(H5::H5File&, nlohmann::json&)>& f) {
  const fs::path dir = tmp / name;
  write_minari(dir, testing::toy_dataset(ActionKind::kDiscrete, 3));  // lengths 2, 5, 3
  nlohmann::json meta = nlohmann::json::parse(testing::read_file(dir / "data" / "metadata.json"));
  {
    H5::H5File file((dir / "data" / "main_data.hdf5").string(), H5F_ACC_RDWR);
    f(file, meta);
  }
  testing::write_file(dir / "data" / "metadata.json", meta.dump());
  return dir;
}

TEST(DataMinari, BadFilesNameTheFileAndField) {
  TempDir tmp;
  h5::quiet();
  auto replace_floats = [](H5::H5File& f, const std::string& name, std::vector<float> v,
                           std::vector<hsize_t> dims) {
    H5Ldelete(f.getId(), name.c_str(), H5P_DEFAULT);
    h5::write_floats(f, name, v.data(), dims, {});
  };
  struct Case {
    const char* name;
    std::function<void(H5::H5File&, nlohmann::json&)> f;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {"short_actions",
       [&](H5::H5File& f, nlohmann::json&) {
         replace_floats(f, "episode_1/actions", {0, 1, 0}, {3});
       },
       "main_data.hdf5: episode_1/actions must have 5 rows"},
      {"nan_obs",
       [&](H5::H5File& f, nlohmann::json&) {
         std::vector<float> v(6 * 3, 0.f);
         v[7] = NAN;
         replace_floats(f, "episode_1/observations", v, {6, 3});
       },
       "observations row 4 column 1"},  // row 2 of episode 1 = flat row 2 + 2
      {"action_out_of_range",
       [&](H5::H5File& f, nlohmann::json&) {
         replace_floats(f, "episode_2/actions", {0, 5, 1}, {3});
       },
       "episode_2/actions row 1: action 5 outside [0, 3)"},
      {"flag_mid_episode",
       [&](H5::H5File& f, nlohmann::json&) {
         H5Ldelete(f.getId(), "episode_1/terminations", H5P_DEFAULT);
         H5::Group g = f.openGroup("episode_1");
         h5::write_bools(g, "terminations", {0, 1, 0, 0, 0}, {});
       },
       "episode_1/terminations row 1: set before the episode's last step"},
      {"missing_rewards",
       [&](H5::H5File& f, nlohmann::json&) {
         H5Ldelete(f.getId(), "episode_0/rewards", H5P_DEFAULT);
       },
       "missing dataset 'episode_0/rewards'"},
      {"total_steps_attr",
       [&](H5::H5File& f, nlohmann::json&) {
         H5::Group g = f.openGroup("episode_0");
         g.removeAttr("total_steps");
         h5::write_int64_attr(g, "total_steps", 9);
       },
       "episode_0 attribute total_steps = 9"},
      {"dict_obs",
       [&](H5::H5File& f, nlohmann::json&) {
         H5Ldelete(f.getId(), "episode_0/observations", H5P_DEFAULT);
         f.createGroup("episode_0/observations");
       },
       "episode_0/observations is a group"},
      {"meta_total_steps", [](H5::H5File&, nlohmann::json& m) { m["total_steps"] = 11; },
       "metadata.json: total_steps = 11 but"},
      {"meta_total_episodes", [](H5::H5File&, nlohmann::json& m) { m["total_episodes"] = 4; },
       "metadata.json: total_episodes = 4 but"},
      {"meta_arrow", [](H5::H5File&, nlohmann::json& m) { m["data_format"] = "arrow"; },
       "metadata.json: data_format is 'arrow'"},
      {"meta_space",
       [](H5::H5File&, nlohmann::json& m) {
         m["action_space"] = R"({"type": "MultiBinary", "n": 3})";
       },
       "action_space type 'MultiBinary' is not supported"},
      {"no_episodes",
       [](H5::H5File& f, nlohmann::json&) {
         for (const char* g : {"episode_0", "episode_1", "episode_2"})
           H5Ldelete(f.getId(), g, H5P_DEFAULT);
       },
       "no episode_{id} groups"},
  };
  for (const Case& c : cases) {
    const fs::path dir = broken(tmp, c.name, c.f);
    const std::string msg = error_of(dir);
    EXPECT_NE(msg.find((dir / "data").string()), std::string::npos) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.needle), std::string::npos) << c.name << ": " << msg;
  }
  const fs::path dir = broken(tmp, "bad_json", [](H5::H5File&, nlohmann::json&) {});
  testing::write_file(dir / "data" / "metadata.json", "{ not json");
  EXPECT_NE(error_of(dir).find("metadata.json: invalid JSON"), std::string::npos);
  testing::write_file(dir / "data" / "main_data.hdf5", "garbage");
  fs::remove(dir / "data" / "metadata.json");
  EXPECT_NE(error_of(dir).find("main_data.hdf5: not an HDF5 file"), std::string::npos);
}

TEST(DataMinari, DiscreteStartIsSubtractedAndMetadataIsOptional) {
  TempDir tmp;
  const Dataset src = testing::toy_dataset(ActionKind::kDiscrete, 3);
  const fs::path dir = broken(tmp, "start", [&](H5::H5File& f, nlohmann::json& m) {
    m["action_space"] = R"({"type": "Discrete", "dtype": "int64", "start": -1, "n": 4})";
    for (int e = 0; e < 3; ++e) {
      const std::string name = "episode_" + std::to_string(e) + "/actions";
      std::vector<int64_t> a(src.actions.begin() + src.episode_begin(e),
                             src.actions.begin() + src.episode_end(e));
      for (auto& x : a) x -= 1;  // stored in [-1, 3)
      H5Ldelete(f.getId(), name.c_str(), H5P_DEFAULT);
      h5::write_int64s(f, name, a.data(), {a.size()}, {});
    }
  });
  const Dataset ds = read_minari(dir);
  EXPECT_EQ(ds.actions, src.actions);
  EXPECT_EQ(ds.num_actions, 4);
  EXPECT_EQ(ds.env_id, "Toy-v0");
  // Without metadata.json: integer actions -> discrete, num_actions = max + 1, no env id.
  fs::remove(dir / "data" / "metadata.json");
  EXPECT_NE(error_of(dir).find("episode_0/actions row 0: action -1 is negative"),
            std::string::npos);
  const fs::path plain = broken(tmp, "plain", [](H5::H5File&, nlohmann::json&) {});
  fs::remove(plain / "data" / "metadata.json");
  const Dataset bare = read_minari(plain);
  testing::expect_same_dataset(bare, src, /*compare_env_id=*/false);
  EXPECT_EQ(bare.num_actions, 3);  // max + 1
  EXPECT_EQ(bare.env_id, "");
}

TEST(DataMinari, WriterRefusesSaOnlyDatasets) {
  TempDir tmp;
  const Dataset sa = without_next_observations(testing::toy_dataset(ActionKind::kDiscrete, 2));
  try {
    write_minari(tmp / "set", sa);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((tmp / "set").string() +
                                         ": the dataset has no next observations"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp / "set"));
}

}  // namespace
}  // namespace batchirl
