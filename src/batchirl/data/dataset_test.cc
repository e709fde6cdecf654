#include "batchirl/data/dataset.h"

#include <gtest/gtest.h>

#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/data/summary.h"
#include "batchirl/data/test_util.h"
#include "batchirl/data/validation.h"

namespace batchirl {
namespace {

using testing::toy_dataset;

TEST(DataDataset, AppendEpisodeLaysOutFlatEpisodesAndFlags) {
  const Dataset ds = toy_dataset(ActionKind::kDiscrete, 4);
  // Lengths 2 + (3e mod 5): 2, 5, 3, 6.
  EXPECT_EQ(ds.episode_lengths(), (std::vector<int64_t>{2, 5, 3, 6}));
  EXPECT_EQ(ds.episode_starts, (std::vector<int64_t>{0, 2, 7, 10, 16}));
  EXPECT_EQ(ds.num_transitions(), 16);
  EXPECT_EQ(ds.num_episodes(), 4);
  EXPECT_EQ(ds.obs_dim(), 3);
  EXPECT_EQ(ds.act_dim(), 1);
  // Episode 0 terminated, 1 truncated, 2 neither (stored as truncated), 3 both.
  EXPECT_EQ(ds.terminated, (std::vector<uint8_t>{0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(ds.truncated, (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 1}));
  EXPECT_NO_THROW(validate(ds, "toy"));
  // Row 7 is episode 2's first row: s = 0.25 * 2 - 0 + 1.5 j.
  EXPECT_FLOAT_EQ(ds.observations(7, 1), 0.5f + 1.5f);
  EXPECT_DOUBLE_EQ(ds.episode_return(1), 0.1 + 0.2 + 0.3 + 0.4 + 0.5 - 5 * 0.05);
}

TEST(DataDataset, EpisodeSubsetAndFirstN) {
  const Dataset ds = toy_dataset(ActionKind::kContinuous, 4);
  const std::vector<int> ids{3, 1, 3};
  const Dataset sub = ds.subset(ids);
  EXPECT_EQ(sub.episode_lengths(), (std::vector<int64_t>{6, 5, 6}));
  EXPECT_NO_THROW(validate(sub, "subset"));
  for (int k = 0; k < 3; ++k) {
    const Episode a = sub.episode(k), b = ds.episode(ids[k]);
    EXPECT_TRUE(a.observations == b.observations);
    EXPECT_TRUE(a.next_observations == b.next_observations);
    EXPECT_TRUE(a.continuous_actions == b.continuous_actions);
    EXPECT_EQ(a.rewards, b.rewards);
    EXPECT_EQ(a.terminated, b.terminated);
    EXPECT_EQ(a.truncated, b.truncated);
    EXPECT_DOUBLE_EQ(sub.episode_return(k), ds.episode_return(ids[k]));
  }
  const Dataset first = ds.first_n_episodes(2);
  EXPECT_EQ(first.num_episodes(), 2);
  EXPECT_EQ(first.num_transitions(), 7);
  EXPECT_EQ(ds.first_n_episodes(99).num_episodes(), 4);
  // Rebuilding from episode() values gives the same dataset.
  Dataset rebuilt = ds.empty_like();
  for (int e = 0; e < ds.num_episodes(); ++e) rebuilt.append_episode(ds.episode(e));
  testing::expect_same_dataset(rebuilt, ds);
  const std::vector<int> bad{4};
  EXPECT_THROW(ds.subset(bad), Error);
}

TEST(DataDataset, ActionSpaceFollowsTheFields) {
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(toy_dataset(ActionKind::kDiscrete, 2).action_space(), ActionSpace::discrete(3));
  Dataset cont = toy_dataset(ActionKind::kContinuous, 4);
  EXPECT_EQ(cont.action_space(), ActionSpace::box(2, -inf, inf));  // bounds unknown
  cont.set_action_space(ActionSpace::box({-1, -2}, {1, 2}));
  EXPECT_EQ(cont.action_kind, ActionKind::kContinuous);
  EXPECT_EQ(cont.num_actions, 0);
  EXPECT_EQ(cont.action_space(), ActionSpace::box({-1, -2}, {1, 2}));
  EXPECT_NO_THROW(validate(cont, "x"));
  // Subsets and empty copies keep the bounds.
  const std::vector<int> ids{1};
  EXPECT_EQ(cont.subset(ids).action_space(), cont.action_space());
  EXPECT_EQ(cont.empty_like().action_space(), cont.action_space());
  Dataset d;
  d.set_action_space(ActionSpace::discrete(5));
  EXPECT_EQ(d.action_kind, ActionKind::kDiscrete);
  EXPECT_EQ(d.num_actions, 5);
  EXPECT_TRUE(d.action_low.empty());
}

TEST(DataDataset, AppendEpisodeRejectsMismatchedShapes) {
  Dataset ds = toy_dataset(ActionKind::kDiscrete, 1);
  Episode ep = ds.episode(0);
  ep.rewards.pop_back();
  EXPECT_THROW(ds.append_episode(ep), Error);
  ep = ds.episode(0);
  ep.observations.conservativeResize(Eigen::NoChange, 2);
  ep.next_observations.conservativeResize(Eigen::NoChange, 2);
  EXPECT_THROW(ds.append_episode(ep), Error);
  ep = ds.episode(0);
  ep.continuous_actions.resize(ep.observations.rows(), 1);
  ep.actions.clear();
  EXPECT_THROW(ds.append_episode(ep), Error);
  EXPECT_THROW(ds.append_episode(Episode{}), Error);
}

TEST(DataSummary, CountsAndReturnStatistics) {
  const Dataset ds = toy_dataset(ActionKind::kDiscrete, 4);
  const DatasetSummary s = summarize(ds);
  EXPECT_EQ(s.episodes, 4);
  EXPECT_EQ(s.transitions, 16);
  EXPECT_EQ(s.num_actions, 3);
  EXPECT_EQ(s.terminated, 2);
  EXPECT_EQ(s.truncated, 3);
  EXPECT_EQ(s.length_min, 2);
  EXPECT_EQ(s.length_max, 6);
  const std::vector<double> r = ds.episode_returns();
  const double mean = (r[0] + r[1] + r[2] + r[3]) / 4;
  double var = 0;
  for (double x : r) var += (x - mean) * (x - mean) / 4;
  EXPECT_NEAR(s.return_mean, mean, 1e-12);
  EXPECT_NEAR(s.return_std, std::sqrt(var), 1e-12);
  const auto j = to_json(s);
  EXPECT_EQ(j["action_kind"], "discrete");
  EXPECT_EQ(j["transitions"], 16);
  EXPECT_NE(to_text(s).find("discrete, 3 actions"), std::string::npos);
}

// validate(): one bad field at a time, message names the source and the field/row.
class DataValidation : public ::testing::Test {
 protected:
  void expect_error(const Dataset& ds, const std::string& needle) {
    try {
      validate(ds, "src.hdf5");
      ADD_FAILURE() << "no error, expected one containing: " << needle;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("src.hdf5"), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
  }
  Dataset ds = toy_dataset(ActionKind::kDiscrete, 4);
};

TEST_F(DataValidation, AcceptsGoodDatasets) {
  EXPECT_NO_THROW(validate(ds, "x"));
  EXPECT_NO_THROW(validate(toy_dataset(ActionKind::kContinuous, 3), "x"));
}

TEST_F(DataValidation, NonFiniteValues) {
  Dataset bad = ds;
  bad.observations(5, 2) = std::numeric_limits<float>::quiet_NaN();
  expect_error(bad, "observations row 5 column 2");
  bad = ds;
  bad.next_observations(3, 0) = std::numeric_limits<float>::infinity();
  expect_error(bad, "next_observations row 3 column 0");
  bad = ds;
  bad.rewards[9] = std::numeric_limits<double>::quiet_NaN();
  expect_error(bad, "rewards row 9");
  Dataset cont = toy_dataset(ActionKind::kContinuous, 2);
  cont.continuous_actions(1, 1) = -std::numeric_limits<float>::infinity();
  expect_error(cont, "actions row 1 column 1");
}

TEST_F(DataValidation, ActionsAndShapes) {
  Dataset bad = ds;
  bad.actions[4] = 3;
  expect_error(bad, "actions row 4: action 3 outside [0, 3)");
  bad = ds;
  bad.actions[0] = -1;
  expect_error(bad, "actions row 0");
  bad = ds;
  bad.rewards.pop_back();
  expect_error(bad, "rows");
  bad = ds;
  bad.next_observations.conservativeResize(15, Eigen::NoChange);
  expect_error(bad, "next_observations is 15x3");
  bad = ds;
  bad.num_actions = 0;
  expect_error(bad, "num_actions");
  expect_error(Dataset{}, "empty");
  bad = ds;
  bad.action_low = {-1};
  bad.action_high = {1};
  expect_error(bad, "discrete dataset has Box action bounds");
  Dataset cont = toy_dataset(ActionKind::kContinuous, 2);
  cont.action_low = {-1, -1, -1};
  cont.action_high = {1, 1, 1};
  expect_error(cont, "action bounds have 3 low and 3 high values for 2 action columns");
  cont.action_low = {-1, 2};
  cont.action_high = {1, 1};
  expect_error(cont, "action bounds column 1: low 2 is not <= high 1");
}

TEST_F(DataValidation, FlagsAndEpisodeStarts) {
  Dataset bad = ds;
  bad.terminated[3] = 1;  // inside episode 1 (rows 2..6)
  expect_error(bad, "terminated row 3: set inside episode 1");
  bad = ds;
  bad.truncated[6] = 0;  // episode 1's end no longer marked
  expect_error(bad, "row 6: last transition of episode 1");
  bad = ds;
  bad.episode_starts = {0, 2, 2, 16};
  expect_error(bad, "not strictly increasing at episode 1");
  bad = ds;
  bad.episode_starts = {0, 2, 7, 10, 15};
  expect_error(bad, "episode_starts ends at 15");
  bad = ds;
  bad.truncated[1] = 2;
  expect_error(bad, "truncated row 1: value 2");
}

TEST(DataValidationFloats, DiscreteActionsFromFloats) {
  const std::vector<double> ok{0, 1, 2, 1};
  EXPECT_EQ(discrete_actions_from_floats(ok, 3, "f", "actions"),
            (std::vector<int32_t>{0, 1, 2, 1}));
  const std::vector<double> frac{0, 1.5};
  EXPECT_THROW(discrete_actions_from_floats(frac, 3, "f", "actions"), Error);
  try {
    discrete_actions_from_floats(frac, 3, "f.hdf5", "actions");
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "f.hdf5: actions row 1: discrete action 1.5 is not an integer");
  }
  const std::vector<double> big{0, 3};
  EXPECT_THROW(discrete_actions_from_floats(big, 3, "f", "actions"), Error);
  const std::vector<double> neg{-1};
  EXPECT_THROW(discrete_actions_from_floats(neg, 0, "f", "actions"), Error);
}

TEST(DataDataset, SubsampleKeepsEveryKthStepWithItsOwnFields) {
  const Dataset ds = toy_dataset(ActionKind::kDiscrete, 4);  // lengths 2, 5, 3, 6
  const Dataset sub = subsample_episodes(ds, 2);
  EXPECT_NO_THROW(validate(sub, "sub"));
  // Positions 0, 2, 4, ... of each episode: 1, 3, 2, 3 steps.
  EXPECT_EQ(sub.episode_lengths(), (std::vector<int64_t>{1, 3, 2, 3}));
  EXPECT_EQ(sub.time_index, (std::vector<int64_t>{0, 0, 2, 4, 0, 2, 0, 2, 4}));
  EXPECT_FALSE(sub.time_steps_are_consecutive());
  for (int e = 0; e < ds.num_episodes(); ++e) {
    for (int64_t j = sub.episode_begin(e); j < sub.episode_end(e); ++j) {
      const int64_t i = ds.episode_begin(e) + sub.time_index[j];  // the original row
      EXPECT_TRUE(sub.observations.row(j) == ds.observations.row(i)) << e << " " << j;
      EXPECT_TRUE(sub.next_observations.row(j) == ds.next_observations.row(i)) << e << " " << j;
      EXPECT_EQ(sub.actions[j], ds.actions[i]);
      EXPECT_EQ(sub.rewards[j], ds.rewards[i]);
    }
  }
  // Episode 0 (terminated) ends at t = 1, not kept: its fragment is truncated. Episode 1
  // (truncated, t = 0..4) keeps its last step t = 4 and so its flags; episode 3 (both flags,
  // t = 0..5) ends at t = 5, not kept.
  EXPECT_EQ(sub.terminated, (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(sub.truncated, (std::vector<uint8_t>{1, 0, 0, 1, 0, 1, 0, 0, 1}));
  const Dataset sub5 = subsample_episodes(ds, 5);  // t = 0 and 5 of episode 3 (its last step)
  EXPECT_EQ(sub5.time_index, (std::vector<int64_t>{0, 0, 0, 0, 5}));
  EXPECT_EQ(sub5.terminated.back(), 1);
  EXPECT_EQ(sub5.truncated.back(), 1);
  // K = 1 changes nothing; K < 1 is an error.
  const Dataset same = subsample_episodes(ds, 1);
  testing::expect_same_dataset(same, ds);
  EXPECT_TRUE(same.time_index.empty());
  EXPECT_THROW(subsample_episodes(ds, 0), Error);
  // Subsampling a subsampled set keeps positions of what is stored, with the original t.
  EXPECT_EQ(subsample_episodes(sub, 2).time_index, (std::vector<int64_t>{0, 0, 4, 0, 0, 4}));
}

// offset o keeps positions o, o + K, ... with their own fields and original t; the last step's
// flags survive only where it is kept, as at offset 0.
TEST(DataDataset, SubsampleOffsetKeepsTheOtherPhase) {
  const Dataset ds = toy_dataset(ActionKind::kDiscrete, 4);  // lengths 2, 5, 3, 6
  const Dataset sub = subsample_episodes(ds, 2, 1);
  EXPECT_NO_THROW(validate(sub, "sub"));
  EXPECT_EQ(sub.episode_lengths(), (std::vector<int64_t>{1, 2, 1, 3}));
  EXPECT_EQ(sub.time_index, (std::vector<int64_t>{1, 1, 3, 1, 1, 3, 5}));
  for (int e = 0; e < ds.num_episodes(); ++e) {
    for (int64_t j = sub.episode_begin(e); j < sub.episode_end(e); ++j) {
      const int64_t i = ds.episode_begin(e) + sub.time_index[j];
      EXPECT_TRUE(sub.observations.row(j) == ds.observations.row(i)) << e << " " << j;
      EXPECT_TRUE(sub.next_observations.row(j) == ds.next_observations.row(i)) << e << " " << j;
      EXPECT_EQ(sub.actions[j], ds.actions[i]);
    }
  }
  // Episode 0 (terminated at t = 1) and episode 3 (both flags at t = 5) keep their last step
  // now; episodes 1 (truncated at t = 4) and 2 end on a dropped step and are truncated fragments.
  EXPECT_EQ(sub.terminated, (std::vector<uint8_t>{1, 0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(sub.truncated, (std::vector<uint8_t>{0, 0, 1, 1, 0, 0, 1}));
  // Offset 0 is the plain rule; an offset outside [0, K), or one that keeps nothing of an
  // episode (episode 0 has 2 steps), is an error naming it.
  testing::expect_same_dataset(subsample_episodes(ds, 2, 0), subsample_episodes(ds, 2));
  EXPECT_THROW(subsample_episodes(ds, 2, 2), Error);
  EXPECT_THROW(subsample_episodes(ds, 2, -1), Error);
  EXPECT_THROW(subsample_episodes(ds, 1, 1), Error);
  try {
    subsample_episodes(ds, 3, 2);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "subsample: episode 0 has 2 steps; offset 2 keeps none of them");
  }
}

TEST(DataDataset, TimeIndexTravelsWithEpisodesSubsetsAndSplits) {
  const Dataset sub = subsample_episodes(toy_dataset(ActionKind::kContinuous, 4), 2);
  const std::vector<int> ids{3, 1};
  const Dataset part = sub.subset(ids);
  EXPECT_EQ(part.time_index, (std::vector<int64_t>{0, 2, 4, 0, 2, 4}));
  EXPECT_EQ(sub.first_n_episodes(2).time_index, (std::vector<int64_t>{0, 0, 2, 4}));
  EXPECT_EQ(sub.episode(1).time_steps, (std::vector<int64_t>{0, 2, 4}));
  Dataset rebuilt = sub.empty_like();
  for (int e = 0; e < sub.num_episodes(); ++e) rebuilt.append_episode(sub.episode(e));
  testing::expect_same_dataset(rebuilt, sub);
  // An indexed episode after plain ones spells out 0, 1, ... for those; a plain one after it too.
  Dataset mixed = toy_dataset(ActionKind::kDiscrete, 1);  // 2 steps
  Episode ep = mixed.episode(0);
  ep.time_steps = {3, 7};
  mixed.append_episode(ep);
  ep.time_steps.clear();
  mixed.append_episode(ep);
  EXPECT_EQ(mixed.time_index, (std::vector<int64_t>{0, 1, 3, 7, 0, 1}));
  EXPECT_NO_THROW(validate(mixed, "mixed"));
  ep.time_steps = {1};
  EXPECT_THROW(mixed.append_episode(ep), Error);  // 1 step for 2 transitions
  EXPECT_EQ(mixed.time_index.size(), 6u);         // and nothing was appended
  // time_steps() fills in the consecutive default.
  EXPECT_EQ(toy_dataset(ActionKind::kDiscrete, 2).time_steps(),
            (std::vector<int64_t>{0, 1, 0, 1, 2, 3, 4}));
  EXPECT_TRUE(toy_dataset(ActionKind::kDiscrete, 2).time_steps_are_consecutive());
}

TEST(DataDataset, ValidateChecksTheTimeIndex) {
  Dataset ds = toy_dataset(ActionKind::kDiscrete, 2);  // lengths 2, 5
  ds.time_index = {0, 3, 1, 2, 5, 6, 9};               // episode 1 starts afresh at 1
  EXPECT_NO_THROW(validate(ds, "ok"));
  auto message = [&](std::vector<int64_t> t) {
    ds.time_index = std::move(t);
    try {
      validate(ds, "x.h5");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(message({0, 1, 2}), "x.h5: time_index has 3 entries, expected 7");
  EXPECT_EQ(message({0, 1, 0, -1, 2, 3, 4}).find("x.h5: time_index row 3: t = -1 is negative"), 0u);
  EXPECT_EQ(message({0, 1, 0, 2, 2, 3, 4}),
            "x.h5: time_index row 4: t = 2 does not follow t = 2 (must increase within episode 1)");
  EXPECT_EQ(message({4, 3, 0, 1, 2, 3, 4}).find("x.h5: time_index row 1: t = 3 does not follow"),
            0u);
}

// (s, a)-only data: no s' anywhere, and every operation keeps it so.
TEST(DataDataset, SaOnlyDatasetsKeepTheirShapeThroughEveryOperation) {
  const Dataset full = toy_dataset(ActionKind::kDiscrete, 4);  // lengths 2, 5, 3, 6
  EXPECT_TRUE(full.has_next_observations());
  const Dataset sa = without_next_observations(full);
  EXPECT_FALSE(sa.has_next_observations());
  EXPECT_EQ(sa.next_observations.rows(), 0);
  EXPECT_EQ(sa.num_transitions(), 16);
  EXPECT_TRUE(sa.observations == full.observations);
  EXPECT_EQ(sa.actions, full.actions);
  EXPECT_NO_THROW(validate(sa, "sa"));
  const std::vector<int> ids{3, 1};
  const Dataset sub = sa.subset(ids);
  EXPECT_FALSE(sub.has_next_observations());
  EXPECT_EQ(sub.num_transitions(), 11);
  EXPECT_NO_THROW(validate(sub, "sub"));
  EXPECT_FALSE(sa.first_n_episodes(2).has_next_observations());
  const Episode ep = sa.episode(1);
  EXPECT_EQ(ep.next_observations.rows(), 0);
  EXPECT_EQ(ep.observations.rows(), 5);
  // Rebuilt from its episodes: the same (s, a)-only dataset.
  Dataset rebuilt = sa.empty_like();
  for (int e = 0; e < sa.num_episodes(); ++e) rebuilt.append_episode(sa.episode(e));
  testing::expect_same_dataset(rebuilt, sa);
  // Subsampling keeps the time steps and no s'.
  const Dataset every2 = subsample_episodes(sa, 2);
  EXPECT_FALSE(every2.has_next_observations());
  EXPECT_EQ(every2.time_index, subsample_episodes(full, 2).time_index);
  EXPECT_NO_THROW(validate(every2, "every2"));
  // One dataset holds one kind of episode.
  Dataset mixed = sa;
  try {
    mixed.append_episode(full.episode(0));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "append_episode: the episode has next observations and the dataset has none");
  }
  mixed = full;
  EXPECT_THROW(mixed.append_episode(ep), Error);
  // Learners that read s' say so in one line.
  try {
    require_next_observations(sa, "dsfn");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "dsfn needs next observations (s'); the dataset has none (an (s, a)-only "
                 "dataset)");
  }
  EXPECT_NO_THROW(require_next_observations(full, "dsfn"));
}

}  // namespace
}  // namespace batchirl
