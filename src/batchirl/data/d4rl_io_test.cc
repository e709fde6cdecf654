#include "batchirl/data/d4rl_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/data/h5_util.h"
#include "batchirl/data/test_util.h"

namespace batchirl {
namespace {

using testing::TempDir;

// The columns of a D4RL file before batchirl's checks, so tests can break them one at a time.
struct RawD4rl {
  hsize_t n = 0, d = 0;
  std::vector<float> obs, next_obs, actions;
  std::vector<hsize_t> act_dims;
  std::vector<double> rewards;
  std::vector<uint8_t> terminals, timeouts;
  bool with_next = true, with_timeouts = true, with_terminals = true;
  std::string bool_type = "enum";  // enum | int8 | uint8 | float
  std::string action_kind;         // metadata/action_kind if not empty
  int num_actions = 0;             // metadata/num_actions if > 0
  int max_episode_steps = 0;       // metadata/max_episode_steps if > 0
  bool obs_rank1 = false;
  std::vector<double> timesteps;  // written as float64 'timesteps' if not empty

  static RawD4rl from(const Dataset& ds) {
    RawD4rl r;
    r.n = ds.num_transitions();
    r.d = ds.obs_dim();
    r.obs.assign(ds.observations.data(), ds.observations.data() + ds.observations.size());
    r.next_obs.assign(ds.next_observations.data(),
                      ds.next_observations.data() + ds.next_observations.size());
    if (ds.action_kind == ActionKind::kDiscrete) {
      r.actions.assign(ds.actions.begin(), ds.actions.end());
      r.act_dims = {r.n};
    } else {
      r.actions.assign(ds.continuous_actions.data(),
                       ds.continuous_actions.data() + ds.continuous_actions.size());
      r.act_dims = {r.n, static_cast<hsize_t>(ds.act_dim())};
    }
    r.rewards = ds.rewards;
    r.terminals = ds.terminated;
    r.timeouts = ds.truncated;
    return r;
  }

  void write_flags(H5::H5File& f, const std::string& name, const std::vector<uint8_t>& v) const {
    const hsize_t dims[1] = {v.size()};
    H5::DataSpace space(1, dims);
    if (bool_type == "enum") {
      h5::write_bools(f, name, v, {});
    } else if (bool_type == "int8") {
      std::vector<int8_t> raw(v.begin(), v.end());
      f.createDataSet(name, H5::PredType::STD_I8LE, space)
          .write(raw.data(), H5::PredType::NATIVE_INT8);
    } else if (bool_type == "uint8") {
      f.createDataSet(name, H5::PredType::STD_U8LE, space)
          .write(v.data(), H5::PredType::NATIVE_UINT8);
    } else {
      std::vector<float> raw(v.begin(), v.end());
      f.createDataSet(name, H5::PredType::IEEE_F32LE, space)
          .write(raw.data(), H5::PredType::NATIVE_FLOAT);
    }
  }

  void write(const std::filesystem::path& path) const {
    H5::H5File f(path.string(), H5F_ACC_TRUNC);
    if (obs_rank1) {
      h5::write_floats(f, "observations", obs.data(), {n * d}, {});
    } else {
      h5::write_floats(f, "observations", obs.data(), {obs.size() / d, d}, {});
    }
    if (with_next) h5::write_floats(f, "next_observations", next_obs.data(), {n, d}, {});
    h5::write_floats(f, "actions", actions.data(), act_dims, {});
    std::vector<float> r(rewards.begin(), rewards.end());
    h5::write_floats(f, "rewards", r.data(), {r.size()}, {});
    if (with_terminals) write_flags(f, "terminals", terminals);
    if (with_timeouts) write_flags(f, "timeouts", timeouts);
    if (!timesteps.empty())
      h5::write_doubles(f, "timesteps", timesteps.data(), {timesteps.size()}, {});
    H5::Group meta = f.createGroup("metadata");
    h5::write_string(meta, "algorithm", "test");
    if (!action_kind.empty()) h5::write_string(meta, "action_kind", action_kind);
    if (num_actions > 0) h5::write_int32_scalar(meta, "num_actions", num_actions);
    if (max_episode_steps > 0) h5::write_int32_scalar(meta, "max_episode_steps", max_episode_steps);
  }
};

std::string d4rl_error_of(const std::filesystem::path& path) {
  try {
    read_d4rl(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DataD4rl, SampleMatchesTheReferenceRows) {
  const Dataset ds =
      read_d4rl(std::string(BATCHIRL_TEST_DATA) + "/datasets/d4rl_cartpole_v1_sample.hdf5");
  const std::vector<testing::RefRow> ref = testing::cartpole_v1_reference();
  ASSERT_EQ(ref.size(), 339u);
  ASSERT_EQ(ds.num_transitions(), 339);
  EXPECT_EQ(ds.num_episodes(), 20);
  EXPECT_EQ(ds.action_kind, ActionKind::kDiscrete);
  EXPECT_EQ(ds.num_actions, 2);
  EXPECT_EQ(ds.obs_dim(), 4);
  int episode = -1;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const testing::RefRow& r = ref[i];
    if (r.t == 0) {
      ++episode;
      EXPECT_EQ(ds.episode_starts[episode], static_cast<int64_t>(i));
    }
    for (int j = 0; j < 4; ++j) {
      // Gymnasium's observation is the float64 state rounded to float32.
      EXPECT_EQ(ds.observations(i, j), static_cast<float>(r.state[j])) << "row " << i;
      EXPECT_EQ(ds.next_observations(i, j), static_cast<float>(r.next_state[j])) << "row " << i;
    }
    EXPECT_EQ(ds.actions[i], r.action);
    EXPECT_EQ(ds.rewards[i], r.reward);
    EXPECT_EQ(ds.terminated[i], r.terminated);
    EXPECT_EQ(ds.truncated[i], r.truncated);
  }
  EXPECT_EQ(episode, 19);
  EXPECT_TRUE(ds.time_index.empty());  // a whole recording, as before time indices existed
}

TEST(DataD4rl, RoundTripIsExact) {
  TempDir tmp;
  for (ActionKind kind : {ActionKind::kDiscrete, ActionKind::kContinuous}) {
    const Dataset ds = testing::toy_dataset(kind, 5);
    const auto path = tmp / "rt.hdf5";
    write_d4rl(path, ds);
    testing::expect_same_dataset(read_d4rl(path), ds);
  }
}

TEST(DataD4rl, RewardsStayFloat32WhenExact) {
  TempDir tmp;
  Dataset ds = testing::toy_dataset(ActionKind::kDiscrete, 3);
  for (double& r : ds.rewards) r = std::round(r * 8) / 8;  // exact in float32
  write_d4rl(tmp / "a.hdf5", ds);
  {
    H5::H5File f((tmp / "a.hdf5").string(), H5F_ACC_RDONLY);
    EXPECT_EQ(f.openDataSet("rewards").getDataType().getSize(), 4u);
  }
  write_d4rl(tmp / "b.hdf5", testing::toy_dataset(ActionKind::kDiscrete, 3));  // 0.1 * k
  H5::H5File f((tmp / "b.hdf5").string(), H5F_ACC_RDONLY);
  EXPECT_EQ(f.openDataSet("rewards").getDataType().getSize(), 8u);
}

TEST(DataD4rl, WithoutNextObservationsUsesTheNextRowAndDropsTimeoutRows) {
  TempDir tmp;
  const Dataset src = testing::toy_dataset(ActionKind::kDiscrete, 4);  // lengths 2, 5, 3, 6
  RawD4rl raw = RawD4rl::from(src);
  raw.with_next = false;
  raw.write(tmp / "f.hdf5");
  const Dataset ds = read_d4rl(tmp / "f.hdf5");
  // Episode 0 ends terminated: kept whole, s' of the terminal row = s. Episodes 1 and 2 end by
  // timeout: their last row is dropped. Episode 3 is both terminated and truncated: kept whole.
  EXPECT_EQ(ds.episode_lengths(), (std::vector<int64_t>{2, 4, 2, 6}));
  EXPECT_EQ(ds.num_transitions(), 14);
  const std::vector<int> source_start{0, 2, 7, 10};
  for (int e = 0; e < 4; ++e) {
    const int64_t b = ds.episode_begin(e);
    for (int64_t k = 0; k < ds.episode_length(e); ++k) {
      const int64_t i = source_start[e] + k;
      EXPECT_TRUE(ds.observations.row(b + k) == src.observations.row(i));
      EXPECT_EQ(ds.actions[b + k], src.actions[i]);
      EXPECT_EQ(ds.rewards[b + k], static_cast<double>(static_cast<float>(src.rewards[i])));
      if (k + 1 < ds.episode_length(e) || e == 1 || e == 2) {
        EXPECT_TRUE(ds.next_observations.row(b + k) == src.observations.row(i + 1));
      }
    }
  }
  EXPECT_TRUE(ds.next_observations.row(1) == ds.observations.row(1));  // terminal: s' = s
  EXPECT_EQ(ds.terminated, (std::vector<uint8_t>{0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(ds.truncated, (std::vector<uint8_t>{0, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 0, 0, 1}));
}

TEST(DataD4rl, WithoutTimeoutsFallsBackToMaxEpisodeSteps) {
  TempDir tmp;
  Dataset src;
  src.num_actions = 2;
  Episode ep;
  ep.observations = RowMatrixF::Random(7, 2);
  ep.next_observations = RowMatrixF::Random(7, 2);
  ep.actions = {0, 1, 0, 1, 0, 1, 1};
  ep.rewards = {1, 2, 3, 4, 5, 6, 7};
  ep.terminated = true;
  src.append_episode(ep);
  RawD4rl raw = RawD4rl::from(src);  // one terminal at row 6
  raw.with_timeouts = false;
  raw.write(tmp / "plain.hdf5");
  const Dataset one = read_d4rl(tmp / "plain.hdf5");
  EXPECT_EQ(one.episode_lengths(), (std::vector<int64_t>{7}));
  raw.max_episode_steps = 3;
  raw.write(tmp / "limit.hdf5");
  const Dataset ds = read_d4rl(tmp / "limit.hdf5");
  EXPECT_EQ(ds.episode_lengths(), (std::vector<int64_t>{3, 3, 1}));
  EXPECT_EQ(ds.truncated, (std::vector<uint8_t>{0, 0, 1, 0, 0, 1, 0}));
  EXPECT_EQ(ds.terminated, (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 1}));
}

TEST(DataD4rl, FragmentAtFileEndIsTruncated) {
  TempDir tmp;
  RawD4rl raw = RawD4rl::from(testing::toy_dataset(ActionKind::kDiscrete, 2));  // lengths 2, 5
  raw.timeouts.back() = 0;  // the file just stops
  raw.write(tmp / "f.hdf5");
  const Dataset ds = read_d4rl(tmp / "f.hdf5");
  EXPECT_EQ(ds.episode_lengths(), (std::vector<int64_t>{2, 5}));
  EXPECT_EQ(ds.truncated.back(), 1);
  raw.with_next = false;
  raw.write(tmp / "g.hdf5");
  EXPECT_EQ(read_d4rl(tmp / "g.hdf5").episode_lengths(), (std::vector<int64_t>{2, 4}));
}

TEST(DataD4rl, AcceptsEveryBoolEncoding) {
  TempDir tmp;
  const Dataset src = testing::toy_dataset(ActionKind::kDiscrete, 4);
  for (const char* type : {"enum", "int8", "uint8", "float"}) {
    RawD4rl raw = RawD4rl::from(src);
    raw.bool_type = type;
    raw.write(tmp / "f.hdf5");
    const Dataset ds = read_d4rl(tmp / "f.hdf5");
    EXPECT_EQ(ds.terminated, src.terminated) << type;
    EXPECT_EQ(ds.truncated, src.truncated) << type;
  }
}

TEST(DataD4rl, InfersTheActionKindWithoutMetadata) {
  TempDir tmp;
  RawD4rl raw = RawD4rl::from(testing::toy_dataset(ActionKind::kDiscrete, 3));
  raw.write(tmp / "d.hdf5");
  Dataset ds = read_d4rl(tmp / "d.hdf5");
  EXPECT_EQ(ds.action_kind, ActionKind::kDiscrete);
  EXPECT_EQ(ds.num_actions, 3);  // max + 1
  raw.num_actions = 5;
  raw.write(tmp / "d5.hdf5");
  EXPECT_EQ(read_d4rl(tmp / "d5.hdf5").num_actions, 5);
  raw.actions[1] = 0.5f;  // not an integer: continuous
  raw.num_actions = 0;
  raw.write(tmp / "c.hdf5");
  ds = read_d4rl(tmp / "c.hdf5");
  EXPECT_EQ(ds.action_kind, ActionKind::kContinuous);
  EXPECT_EQ(ds.act_dim(), 1);
  EXPECT_EQ(ds.continuous_actions(1, 0), 0.5f);
  raw = RawD4rl::from(testing::toy_dataset(ActionKind::kContinuous, 3));
  raw.write(tmp / "c2.hdf5");
  EXPECT_EQ(read_d4rl(tmp / "c2.hdf5").act_dim(), 2);
}

TEST(DataD4rl, BadFilesNameTheFileAndField) {
  TempDir tmp;
  const RawD4rl good = RawD4rl::from(testing::toy_dataset(ActionKind::kDiscrete, 4));
  struct Case {
    const char* name;
    std::function<void(RawD4rl&)> mutate;
    std::string needle;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Case> cases = {
      {"nan_obs", [&](RawD4rl& r) { r.obs[5 * 3 + 1] = nan; }, "observations row 5 column 1"},
      {"inf_next", [&](RawD4rl& r) { r.next_obs[2 * 3] = INFINITY; },
       "next_observations row 2 column 0"},
      {"nan_reward", [&](RawD4rl& r) { r.rewards[4] = nan; }, "rewards row 4"},
      {"short_rewards", [](RawD4rl& r) { r.rewards.pop_back(); }, "rewards must have shape (16,)"},
      {"obs_rank1", [](RawD4rl& r) { r.obs_rank1 = true; },
       "observations must have shape (N, obs_dim)"},
      {"short_obs", [](RawD4rl& r) { r.obs.resize(r.obs.size() - 3); },
       "actions must have shape (15,)"},
      {"action_out_of_range",
       [](RawD4rl& r) {
         r.action_kind = "discrete";
         r.num_actions = 3;
         r.actions[2] = 7;
       },
       "actions row 2: action 7 outside [0, 3)"},
      {"fractional_action",
       [](RawD4rl& r) {
         r.action_kind = "discrete";
         r.actions[6] = 1.25f;
       },
       "actions row 6: discrete action 1.25 is not an integer"},
      {"bad_kind", [](RawD4rl& r) { r.action_kind = "fuzzy"; }, "metadata/action_kind"},
      {"missing_terminals", [](RawD4rl& r) { r.with_terminals = false; },
       "missing dataset 'terminals'"},
      {"bool_not_01",
       [](RawD4rl& r) {
         r.bool_type = "int8";
         r.terminals[3] = 2;
       },
       "terminals row 3: value 2 is not a bool"},
      {"short_timeouts", [](RawD4rl& r) { r.timeouts.pop_back(); },
       "timeouts has 15 rows, expected 16"},
  };
  for (const Case& c : cases) {
    RawD4rl raw = good;
    c.mutate(raw);
    const auto path = tmp / (std::string(c.name) + ".hdf5");
    raw.write(path);
    const std::string msg = d4rl_error_of(path);
    EXPECT_NE(msg.find(path.string()), std::string::npos) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.needle), std::string::npos) << c.name << ": " << msg;
  }
}

TEST(DataD4rl, BrokenFilesAreErrorsNotCrashes) {
  TempDir tmp;
  testing::write_file(tmp / "empty.hdf5", "");
  EXPECT_EQ(d4rl_error_of(tmp / "empty.hdf5"),
            (tmp / "empty.hdf5").string() + ": not an HDF5 file");
  testing::write_file(tmp / "garbage.hdf5", std::string(4096, '\x5a') + "\x89HDF garbage");
  EXPECT_EQ(d4rl_error_of(tmp / "garbage.hdf5"),
            (tmp / "garbage.hdf5").string() + ": not an HDF5 file");
  EXPECT_EQ(d4rl_error_of(tmp / "missing.hdf5"),
            (tmp / "missing.hdf5").string() + ": no such file");
  { H5::H5File f((tmp / "nodata.hdf5").string(), H5F_ACC_TRUNC); }
  EXPECT_NE(d4rl_error_of(tmp / "nodata.hdf5").find("missing dataset 'observations'"),
            std::string::npos);
  {
    H5::H5File f((tmp / "strobs.hdf5").string(), H5F_ACC_TRUNC);
    h5::write_string(f, "observations", "not numbers");
  }
  EXPECT_NE(d4rl_error_of(tmp / "strobs.hdf5").find("'observations' is not numeric"),
            std::string::npos);
  {
    H5::H5File f((tmp / "zero.hdf5").string(), H5F_ACC_TRUNC);
    const float none = 0;
    h5::write_floats(f, "observations", &none, {0, 4}, {});
  }
  EXPECT_NE(d4rl_error_of(tmp / "zero.hdf5").find("observations is empty"), std::string::npos);
  // A truncated copy of a real file.
  const std::string full = testing::read_file(std::string(BATCHIRL_TEST_DATA) +
                                              "/datasets/d4rl_cartpole_v1_sample.hdf5");
  testing::write_file(tmp / "cut.hdf5", full.substr(0, full.size() / 2));
  EXPECT_NE(d4rl_error_of(tmp / "cut.hdf5").find((tmp / "cut.hdf5").string()), std::string::npos);
}

TEST(DataD4rl, WriterRefusesInvalidDatasetsAndLeavesNoFile) {
  TempDir tmp;
  Dataset ds = testing::toy_dataset(ActionKind::kDiscrete, 2);
  ds.actions[0] = 9;
  EXPECT_THROW(write_d4rl(tmp / "out.hdf5", ds), Error);
  EXPECT_FALSE(std::filesystem::exists(tmp / "out.hdf5"));
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path()));
}

TEST(DataD4rl, TimeIndexRoundTripsAndWholeEpisodesStoreNone) {
  TempDir tmp;
  for (ActionKind kind : {ActionKind::kDiscrete, ActionKind::kContinuous}) {
    const Dataset sub = subsample_episodes(testing::toy_dataset(kind, 5), 2);
    ASSERT_FALSE(sub.time_index.empty());
    write_d4rl(tmp / "sub.hdf5", sub);
    const Dataset back = read_d4rl(tmp / "sub.hdf5");
    testing::expect_same_dataset(back, sub);
    H5::H5File f((tmp / "sub.hdf5").string(), H5F_ACC_RDONLY);
    EXPECT_TRUE(h5::exists(f, "timesteps"));
  }
  // Whole episodes write no timesteps (files stay as older versions wrote them), even when the
  // index spells out 0, 1, ...
  Dataset whole = testing::toy_dataset(ActionKind::kDiscrete, 3);
  write_d4rl(tmp / "plain.hdf5", whole);
  whole.time_index = whole.time_steps();
  write_d4rl(tmp / "spelled.hdf5", whole);
  EXPECT_EQ(testing::read_file(tmp / "plain.hdf5"), testing::read_file(tmp / "spelled.hdf5"));
  H5::H5File f((tmp / "plain.hdf5").string(), H5F_ACC_RDONLY);
  EXPECT_FALSE(h5::exists(f, "timesteps"));
  EXPECT_TRUE(read_d4rl(tmp / "plain.hdf5").time_index.empty());
}

TEST(DataD4rl, BadTimestepsNameTheFileAndRow) {
  TempDir tmp;
  const Dataset src = testing::toy_dataset(ActionKind::kDiscrete, 2);  // lengths 2, 5
  RawD4rl raw = RawD4rl::from(src);
  raw.timesteps = {0, 4, 0, 1, 5, 9, 10};
  raw.write(tmp / "ok.hdf5");
  EXPECT_EQ(read_d4rl(tmp / "ok.hdf5").time_index, (std::vector<int64_t>{0, 4, 0, 1, 5, 9, 10}));
  // 0, 1, ... in every episode reads as no index.
  raw.timesteps = {0, 1, 0, 1, 2, 3, 4};
  raw.write(tmp / "plain.hdf5");
  EXPECT_TRUE(read_d4rl(tmp / "plain.hdf5").time_index.empty());
  struct Case {
    const char* name;
    std::vector<double> t;
    bool with_next;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {"decreasing",
       {0, 4, 0, 3, 2, 9, 10},
       true,
       "timesteps row 4: t = 2 does not follow t = 3 (must increase within an episode)"},
      {"negative", {0, 4, -2, 3, 4, 9, 10}, true, "timesteps row 2: -2 is not a non-negative"},
      {"fraction", {0, 4, 0, 1.5, 2, 9, 10}, true, "timesteps row 3: 1.5 is not"},
      {"short", {0, 4, 0}, true, "timesteps must have shape (7,)"},
  };
  for (const Case& c : cases) {
    RawD4rl r = raw;
    r.timesteps = c.t;
    r.with_next = c.with_next;
    const auto path = tmp / (std::string(c.name) + ".hdf5");
    r.write(path);
    const std::string msg = d4rl_error_of(path);
    EXPECT_EQ(msg.rfind(path.string() + ": ", 0), 0u) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.needle), std::string::npos) << c.name << ": " << msg;
  }
}

// An (s, a)-only dataset is written without next_observations and with timesteps (even 0, 1,
// ...), which reads back as (s, a)-only: every row, no s' derived from the next row.
TEST(DataD4rl, SaOnlyDatasetsRoundTripThroughTimesteps) {
  TempDir tmp;
  for (ActionKind kind : {ActionKind::kDiscrete, ActionKind::kContinuous}) {
    for (int every : {1, 2}) {
      const Dataset sa =
          without_next_observations(subsample_episodes(testing::toy_dataset(kind, 5), every));
      write_d4rl(tmp / "sa.hdf5", sa);
      {
        H5::H5File f((tmp / "sa.hdf5").string(), H5F_ACC_RDONLY);
        EXPECT_FALSE(h5::exists(f, "next_observations"));
        EXPECT_TRUE(h5::exists(f, "timesteps"));
      }
      const Dataset back = read_d4rl(tmp / "sa.hdf5");
      EXPECT_FALSE(back.has_next_observations());
      EXPECT_EQ(back.num_transitions(), sa.num_transitions());  // the timeout rows stay
      testing::expect_same_dataset(back, sa);
    }
  }
}

}  // namespace
}  // namespace batchirl
