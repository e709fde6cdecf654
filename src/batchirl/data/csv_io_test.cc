#include "batchirl/data/csv_io.h"

#include <gtest/gtest.h>

#include "batchirl/core/error.h"
#include "batchirl/data/test_util.h"

namespace batchirl {
namespace {

using testing::TempDir;

std::string error_of(const std::filesystem::path& path) {
  try {
    read_csv(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DataCsv, RoundTripIsExact) {
  TempDir tmp;
  for (ActionKind kind : {ActionKind::kDiscrete, ActionKind::kContinuous}) {
    Dataset ds = testing::toy_dataset(kind, 5);
    // Values whose shortest decimal form is long, to exercise exact round trips.
    ds.observations(0, 0) = 0.1f / 3.0f;
    ds.rewards[1] = 1.0 / 3.0;
    ds.rewards[2] = -1e-300;
    write_csv(tmp / "rt.csv", ds);
    testing::expect_same_dataset(read_csv(tmp / "rt.csv"), ds);
  }
}

TEST(DataCsv, WritesTheDocumentedLayout) {
  const Dataset ds = testing::toy_dataset(ActionKind::kDiscrete, 1);
  const std::string text = to_csv(ds);
  EXPECT_NE(text.find("# env_id=Toy-v0\n# action_kind=discrete\n# num_actions=3\n"
                      "episode,t,obs_0,obs_1,obs_2,action,reward,terminated,truncated,"
                      "next_obs_0,next_obs_1,next_obs_2\n"
                      "0,0,0,1.5,3,0,0.1,0,0,-0.125,1.376,2.877\n"
                      "0,1,-0.125,1.376,2.877,1,0.2,1,0,-0.25,1.252,2.754\n"),
            std::string::npos)
      << text;
  const std::string cont = to_csv(testing::toy_dataset(ActionKind::kContinuous, 1));
  EXPECT_NE(cont.find(",action_0,action_1,reward,"), std::string::npos) << cont;
}

TEST(DataCsv, ReadsHandWrittenFiles) {
  TempDir tmp;
  // Columns reordered, an extra column, no comments, the last episode just stops.
  testing::write_file(
      tmp / "h.csv",
      "t,episode,note,obs_1,obs_0,next_obs_0,next_obs_1,action,reward,truncated,terminated\n"
      "0,7,x,0.5,1,2,0.25,1,1.5,0,0\n"
      "1,7,y,0.25,2,3,0.125,0,-1,0,1\n"
      "\n"
      "3,2,z,1e-3,+4,5,6,4.0,2,0,0\r\n");
  const Dataset ds = read_csv(tmp / "h.csv");
  EXPECT_EQ(ds.episode_lengths(), (std::vector<int64_t>{2, 1}));
  EXPECT_EQ(ds.num_actions, 5);
  EXPECT_EQ(ds.actions, (std::vector<int32_t>{1, 0, 4}));
  EXPECT_EQ(ds.observations(0, 0), 1.0f);
  EXPECT_EQ(ds.observations(0, 1), 0.5f);
  EXPECT_EQ(ds.observations(2, 0), 4.0f);
  EXPECT_EQ(ds.next_observations(1, 1), 0.125f);
  EXPECT_EQ(ds.rewards, (std::vector<double>{1.5, -1, 2}));
  EXPECT_EQ(ds.terminated, (std::vector<uint8_t>{0, 1, 0}));
  EXPECT_EQ(ds.truncated, (std::vector<uint8_t>{0, 0, 1}));
  EXPECT_EQ(ds.env_id, "");
  // t rises by 1 in every episode (the second starts at 3): read as before, with no time index.
  EXPECT_TRUE(ds.time_index.empty());
}

TEST(DataCsv, NonConsecutiveTBecomesTheTimeIndex) {
  TempDir tmp;
  testing::write_file(tmp / "s.csv",
                      "episode,t,obs_0,action,reward,terminated,truncated,next_obs_0\n"
                      "0,0,1,1,1,0,0,2\n"
                      "0,20,21,0,1,0,0,22\n"
                      "0,40,41,1,1,1,0,42\n"
                      "1,5,6,0,1,0,0,7\n"
                      "1,6,7,0,1,0,1,8\n");
  const Dataset ds = read_csv(tmp / "s.csv");
  EXPECT_EQ(ds.episode_lengths(), (std::vector<int64_t>{3, 2}));
  // Every row's own t, the consecutive episode's too.
  EXPECT_EQ(ds.time_index, (std::vector<int64_t>{0, 20, 40, 5, 6}));
  EXPECT_EQ(ds.next_observations(1, 0), 22.0f);  // each row keeps its own s'
  EXPECT_EQ(ds.terminated, (std::vector<uint8_t>{0, 0, 1, 0, 0}));
}

TEST(DataCsv, TimeIndexRoundTrips) {
  TempDir tmp;
  for (ActionKind kind : {ActionKind::kDiscrete, ActionKind::kContinuous}) {
    const Dataset sub = subsample_episodes(testing::toy_dataset(kind, 5), 3);
    ASSERT_FALSE(sub.time_index.empty());
    write_csv(tmp / "sub.csv", sub);
    testing::expect_same_dataset(read_csv(tmp / "sub.csv"), sub);
  }
  const std::string text =
      to_csv(subsample_episodes(testing::toy_dataset(ActionKind::kDiscrete, 2), 3));
  // Episode 1 (5 steps) keeps t = 0 and 3.
  EXPECT_NE(text.find("\n1,3,"), std::string::npos) << text;
  EXPECT_EQ(text.find("\n1,1,"), std::string::npos) << text;
}

TEST(DataCsv, BadLinesNameFileLineAndColumn) {
  TempDir tmp;
  const std::string head =
      "# num_actions=2\nepisode,t,obs_0,action,reward,terminated,truncated,next_obs_0\n";
  struct Case {
    const char* name;
    std::string body;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {"number", "0,0,abc,1,1,0,0,1\n",
       "line 3 column 3 (obs_0): cannot parse as a float32 number: 'abc'"},
      {"nan", "0,0,1,1,nan,0,0,1\n", "line 3 column 5 (reward): value is not finite: 'nan'"},
      {"fields", "0,0,1,1,1,0,0,1\n0,1,1,1,1,0\n", "line 4: 6 fields, header has 8"},
      {"range", "0,0,1,2,1,0,0,1\n",
       "line 3 column 4 (action): discrete action must be an integer in [0, 2), got '2'"},
      {"fraction", "0,0,1,0.5,1,0,0,1\n", "line 3 column 4 (action)"},
      {"flag", "0,0,1,1,1,0,7,1\n", "line 3 column 7 (truncated): expected 0 or 1, got '7'"},
      {"t_back", "0,0,1,1,1,0,0,1\n0,2,1,1,1,0,0,1\n0,1,1,1,1,0,0,1\n",
       "line 5 column 2 (t): t must increase within an episode (after 2 in episode 0), got '1'"},
      {"t_same", "0,3,1,1,1,0,0,1\n0,3,1,1,1,0,0,1\n",
       "line 4 column 2 (t): t must increase within an episode (after 3 in episode 0), got '3'"},
      {"t_negative", "0,-1,1,1,1,0,0,1\n", "line 3 column 2 (t): t must be >= 0, got '-1'"},
      {"mid_episode", "0,0,1,1,1,1,0,1\n0,1,1,1,1,0,0,1\n",
       "line 4: episode 0 continues after a row with terminated/truncated set (line 3)"},
      {"reappears", "0,0,1,1,1,1,0,1\n1,0,1,1,1,1,0,1\n0,0,1,1,1,1,0,1\n",
       "line 5 column 1 (episode): episode seen before"},
      {"episode_int", "x,0,1,1,1,0,0,1\n",
       "line 3 column 1 (episode): cannot parse as an integer: 'x'"},
      {"no_rows", "", "no data rows after the header"},
  };
  for (const Case& c : cases) {
    const auto path = tmp / (std::string(c.name) + ".csv");
    testing::write_file(path, head + c.body);
    const std::string msg = error_of(path);
    EXPECT_EQ(msg.rfind(path.string() + ": ", 0), 0u) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.needle), std::string::npos) << c.name << ": " << msg;
  }
  testing::write_file(tmp / "empty.csv", "");
  EXPECT_NE(error_of(tmp / "empty.csv").find("empty file"), std::string::npos);
  testing::write_file(tmp / "nohdr.csv",
                      "episode,t,obs_0,action,reward,terminated,next_obs_0\n0,0,1,1,1,1,1\n");
  EXPECT_NE(error_of(tmp / "nohdr.csv").find("line 1: header has no column 'truncated'"),
            std::string::npos);
  testing::write_file(tmp / "dup.csv", "episode,t,t\n");
  EXPECT_NE(error_of(tmp / "dup.csv").find("duplicate column 't'"), std::string::npos);
  testing::write_file(tmp / "garbage.csv", std::string("\x01\xff\xfe,\x00zz\n\x7f", 10));
  EXPECT_NE(error_of(tmp / "garbage.csv").find("header has no column"), std::string::npos);
}

TEST(DataCsv, SaOnlyDatasetsHaveNoNextObsColumnsAndRoundTrip) {
  TempDir tmp;
  for (ActionKind kind : {ActionKind::kDiscrete, ActionKind::kContinuous}) {
    for (int every : {1, 3}) {
      const Dataset sa =
          without_next_observations(subsample_episodes(testing::toy_dataset(kind, 4), every));
      const std::string text = to_csv(sa);
      EXPECT_EQ(text.find("next_obs_"), std::string::npos) << text;
      write_csv(tmp / "sa.csv", sa);
      const Dataset back = read_csv(tmp / "sa.csv");
      EXPECT_FALSE(back.has_next_observations());
      testing::expect_same_dataset(back, sa);
    }
  }
}

}  // namespace
}  // namespace batchirl
