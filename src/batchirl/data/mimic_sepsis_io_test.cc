#include "batchirl/data/mimic_sepsis_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/data/split.h"
#include "batchirl/data/test_util.h"

namespace batchirl {
namespace {

namespace fs = std::filesystem;
using testing::cli;
using testing::run_command;
using testing::TempDir;

const std::string kDir = std::string(BATCHIRL_TEST_DATA) + "/mimic_sepsis";
const std::string kNormalised = kDir + "/sepsis_final_data_withTimes.csv";
const std::string kRaw = kDir + "/sepsis_final_data_RAW_withTimes.csv";

std::string quoted_path(const fs::path& p) {
  std::string out = "'";
  out.append(p.string());
  out.push_back('\'');
  return out;
}

// The file as a table of strings: an oracle independent of the reader's parser.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  static std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) out.push_back(f);
    if (!line.empty() && line.back() == ',') out.push_back("");
    return out;
  }
  static Table read(const fs::path& path) {
    Table t;
    std::stringstream ss(testing::read_file(path));
    std::string line;
    std::getline(ss, line);
    t.header = split(line);
    while (std::getline(ss, line)) t.rows.push_back(split(line));
    return t;
  }
  int col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<int>(it - header.begin());
  }
  std::string text() const {
    std::string out;
    auto put = [&](const std::vector<std::string>& fields) {
      for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
      out += "\n";
    };
    put(header);
    for (const auto& r : rows) put(r);
    return out;
  }
  // GCC 12 warns falsely (-Wrestrict) about short literals assigned to a field in place.
  void set(std::size_t row, std::size_t col, std::string value) { rows[row][col].swap(value); }
  // The first n trajectories (rows with traj <= n).
  Table first(int n) const {
    Table t{header, {}};
    for (const auto& r : rows) {
      if (std::stoi(r[0]) <= n) t.rows.push_back(r);
    }
    return t;
  }
};

void expect_error(const std::string& text, const std::string& want) {
  TempDir tmp;
  testing::write_file(tmp / "c.csv", text);
  try {
    read_mimic_sepsis(tmp / "c.csv");
    ADD_FAILURE() << "no error, wanted: " << want;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

MimicSepsisCohort read_text(const std::string& text, const MimicSepsisSettings& settings = {}) {
  TempDir tmp;
  testing::write_file(tmp / "c.csv", text);
  return read_mimic_sepsis(tmp / "c.csv", settings);
}

TEST(DataMimicSepsis, HeaderIsThePipelines) {
  const std::vector<std::string> cols = mimic_sepsis_columns();
  ASSERT_EQ(cols.size(), 54u);
  EXPECT_EQ(cols.front(), "traj");
  EXPECT_EQ(cols[4], "m:icustayid");
  EXPECT_EQ(cols[7], "o:max_dose_vaso");
  EXPECT_EQ(cols[51], "o:output_4hourly");
  EXPECT_EQ(cols.back(), "r:reward");
  EXPECT_EQ(Table::read(kNormalised).header, cols);
  EXPECT_EQ(Table::read(kRaw).header, cols);
}

TEST(DataMimicSepsis, Vaso5IsTheThesisTask) {
  const MimicSepsisCohort c = read_mimic_sepsis(kNormalised);
  const Dataset& ds = c.dataset;
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
  EXPECT_EQ(c.variant, "normalised");
  EXPECT_EQ(ds.env_id, "mimic-sepsis-vaso5");
  EXPECT_EQ(ds.num_episodes(), 40);
  EXPECT_EQ(ds.num_actions, 5);
  ASSERT_EQ(ds.obs_dim(), 46);
  ASSERT_EQ(c.feature_names.size(), 46u);
  EXPECT_EQ(std::count(c.feature_names.begin(), c.feature_names.end(), "max_dose_vaso"), 0);
  EXPECT_EQ(std::count(c.feature_names.begin(), c.feature_names.end(), "input_4hourly"), 1);
  EXPECT_EQ(c.died + c.survived, 40);
  EXPECT_EQ(c.died, 16);  // as the generator printed
  EXPECT_EQ(c.no_outcome, 0);

  // Row by row against the text, parsed here independently.
  const Table t = Table::read(kNormalised);
  ASSERT_EQ(ds.num_transitions(), static_cast<int64_t>(t.rows.size()));
  std::vector<int> obs_cols;
  for (const std::string& f : c.feature_names) obs_cols.push_back(t.col("o:" + f));
  const int c_action = t.col("a:action"), c_reward = t.col("r:reward");
  int e = -1;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& r = t.rows[i];
    if (r[1] == "0") {
      ++e;
      ASSERT_EQ(ds.episode_begin(e), static_cast<int64_t>(i));
      EXPECT_EQ(c.traj_ids[e], std::stoll(r[0]));
      EXPECT_EQ(c.icustay_ids[e], static_cast<int64_t>(std::stod(r[4])));
    }
    for (int j = 0; j < 46; ++j) {
      ASSERT_EQ(ds.observations(i, j), std::strtof(r[obs_cols[j]].c_str(), nullptr))
          << "row " << i << " " << c.feature_names[j];
    }
    EXPECT_EQ(ds.actions[i], std::stoi(r[c_action]) % 5);
    EXPECT_EQ(ds.rewards[i], std::stod(r[c_reward]));
    const bool last = static_cast<int64_t>(i) + 1 == ds.episode_end(e);
    EXPECT_EQ(ds.terminated[i], last ? 1 : 0) << i;
    EXPECT_EQ(ds.truncated[i], 0) << i;
    if (last) {
      EXPECT_TRUE(ds.rewards[i] == 1.0 || ds.rewards[i] == -1.0) << i;
      EXPECT_TRUE(ds.next_observations.row(i) == ds.observations.row(i)) << i;
    } else {
      EXPECT_EQ(ds.rewards[i], 0.0) << i;
      EXPECT_TRUE(ds.next_observations.row(i) == ds.observations.row(i + 1)) << i;
    }
  }
  EXPECT_EQ(e, 39);
  EXPECT_EQ(ds.episode_length(0), 20);
  // Every bin occurs in this cohort, so the 5 actions are all used.
  EXPECT_EQ(std::set<int32_t>(ds.actions.begin(), ds.actions.end()).size(), 5u);
}

TEST(DataMimicSepsis, Full25AndTheDoseColumns) {
  const Table t = Table::read(kNormalised);
  const MimicSepsisCohort full = read_mimic_sepsis(kNormalised, {.task = MimicSepsisTask::kFull25});
  EXPECT_EQ(full.dataset.env_id, "mimic-sepsis-full25");
  EXPECT_EQ(full.dataset.num_actions, 25);
  ASSERT_EQ(full.dataset.obs_dim(), 45);
  for (const char* leak : {"max_dose_vaso", "input_4hourly"}) {
    EXPECT_EQ(std::count(full.feature_names.begin(), full.feature_names.end(), leak), 0) << leak;
  }
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    ASSERT_EQ(full.dataset.actions[i], std::stoi(t.rows[i][t.col("a:action")]));
  }
  EXPECT_GT(std::set<int32_t>(full.dataset.actions.begin(), full.dataset.actions.end()).size(), 5u);

  for (MimicSepsisTask task : {MimicSepsisTask::kVaso5, MimicSepsisTask::kFull25}) {
    const MimicSepsisCohort all =
        read_mimic_sepsis(kNormalised, {.task = task, .keep_dose_features = true});
    ASSERT_EQ(all.dataset.obs_dim(), 47);
    EXPECT_EQ(all.feature_names[2], "max_dose_vaso");
    // The leak the default drops: the vasopressor bin is 0 exactly where the dose column is at
    // its zero-dose value log(0.1).
    for (int64_t i = 0; i < all.dataset.num_transitions(); ++i) {
      const bool zero_dose = std::fabs(all.dataset.observations(i, 2) + 2.302585f) < 1e-5f;
      ASSERT_EQ(zero_dose, all.dataset.actions[i] % 5 == 0) << i;
    }
  }
  EXPECT_EQ(mimic_sepsis_feature_names({.task = MimicSepsisTask::kFull25}), full.feature_names);
}

TEST(DataMimicSepsis, RawVariantReadsToTheSameEpisodes) {
  const MimicSepsisCohort norm = read_mimic_sepsis(kNormalised);
  const MimicSepsisCohort raw = read_mimic_sepsis(kRaw);
  EXPECT_TRUE(raw.warnings.empty()) << raw.warnings.front();
  EXPECT_EQ(raw.variant, "raw");
  EXPECT_EQ(raw.dataset.episode_starts, norm.dataset.episode_starts);
  EXPECT_EQ(raw.dataset.actions, norm.dataset.actions);
  EXPECT_EQ(raw.dataset.rewards, norm.dataset.rewards);
  EXPECT_EQ(raw.dataset.terminated, norm.dataset.terminated);
  EXPECT_EQ(raw.feature_names, norm.feature_names);
  EXPECT_FALSE(raw.dataset.observations.isApprox(norm.dataset.observations));
  // Raw heart rates are beats per minute, normalised ones z-scores.
  const int hr =
      static_cast<int>(std::find(raw.feature_names.begin(), raw.feature_names.end(), "HR") -
                       raw.feature_names.begin());
  EXPECT_GT(raw.dataset.observations.col(hr).minCoeff(), 20.0f);
  EXPECT_LT(std::fabs(norm.dataset.observations.col(hr).mean()), 1e-3f);
}

TEST(DataMimicSepsis, ToleratesCrlfAMissingFinalNewlineAndReorderedColumns) {
  const Table t = Table::read(kNormalised).first(3);
  const MimicSepsisCohort want = read_text(t.text());
  std::string crlf;
  for (char ch : t.text()) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  crlf.resize(crlf.size() - 2);
  testing::expect_same_dataset(read_text(crlf).dataset, want.dataset);
  // Columns in another order (traj and the reward swapped to the end and the front).
  Table moved = t;
  auto swap_cols = [&](int a, int b) {
    std::swap(moved.header[a], moved.header[b]);
    for (auto& r : moved.rows) std::swap(r[a], r[b]);
  };
  swap_cols(0, 53);
  swap_cols(7, 20);
  testing::expect_same_dataset(read_text(moved.text()).dataset, want.dataset);
}

// Each mutation of a small valid cohort fails with one line naming the place.
TEST(DataMimicSepsis, StrictErrorsNameFileLineAndColumn) {
  const Table base = Table::read(kNormalised).first(3);
  ASSERT_EQ(base.rows.size(), 20u + 7u + 10u) << "traj lengths of the committed file changed";
  const int hr = base.col("o:HR"), action = base.col("a:action"), reward = base.col("r:reward");
  struct Case {
    std::string name;
    std::function<void(Table&)> mutate;
    std::string want;
  };
  const std::vector<Case> cases = {
      {"missing column",
       [&](Table& t) {
         t.header.erase(t.header.begin() + hr);
         for (auto& r : t.rows) r.erase(r.begin() + hr);
       },
       "c.csv: line 1: header lacks 1 column: o:HR"},
      {"extra column",
       [](Table& t) {
         t.header.push_back("o:Albumin");
         for (auto& r : t.rows) r.push_back("1");
       },
       "c.csv: line 1 column 55: unexpected column 'o:Albumin'"},
      {"pandas index",
       [](Table& t) {
         t.header.insert(t.header.begin(), "");
         for (std::size_t i = 0; i < t.rows.size(); ++i)
           t.rows[i].insert(t.rows[i].begin(), std::to_string(i));
       },
       "line 1 column 1: unexpected column '' (a pandas index?"},
      {"duplicate column", [&](Table& t) { t.header[hr] = "o:SysBP"; },
       "c.csv: line 1 column 14: duplicate column 'o:SysBP' (also column 13)"},
      {"not a number", [&](Table& t) { t.set(1, hr, "abc"); },
       "c.csv: line 3 column 13 (o:HR): cannot parse as a number: 'abc'"},
      {"empty field (NaN)", [&](Table& t) { t.set(1, hr, ""); },
       "line 3 column 13 (o:HR): empty field (pandas writes NaN as an empty field): ''"},
      {"nan", [&](Table& t) { t.set(1, hr, "nan"); },
       "line 3 column 13 (o:HR): value is not finite: 'nan'"},
      {"inf", [&](Table& t) { t.set(4, 5, "-inf"); },
       "line 6 column 6 (o:gender): value is not finite: '-inf'"},
      {"beyond float32", [&](Table& t) { t.set(1, hr, "1e39"); },
       "line 3 column 13 (o:HR): value is outside the float32 range: '1e39'"},
      {"meta not a number", [](Table& t) { t.set(0, 4, "x"); },
       "line 2 column 5 (m:icustayid): cannot parse as a number: 'x'"},
      {"fractional step", [](Table& t) { t.set(2, 1, "2.5"); },
       "line 4 column 2 (step): expected an integer, got '2.5'"},
      {"action 25", [&](Table& t) { t.set(0, action, "25"); },
       "line 2 column 53 (a:action): a:action must be an integer in 0..24"},
      {"action -1", [&](Table& t) { t.set(0, action, "-1"); }, "got '-1'"},
      {"action 2.5", [&](Table& t) { t.set(0, action, "2.5"); },
       "line 2 column 53 (a:action): expected an integer, got '2.5'"},
      {"reward 0.5", [&](Table& t) { t.set(19, reward, "0.5"); },
       "line 21 column 54 (r:reward): r:reward must be -1, 0 or 1, got '0.5'"},
      {"reward before the end", [&](Table& t) { t.set(3, reward, "-1.0"); },
       "c.csv: line 5 column 54 (r:reward): reward -1 before the last row of trajectory 1 "
       "(line 6 continues it)"},
      {"swapped rows", [](Table& t) { std::swap(t.rows[3], t.rows[4]); },
       "line 5 column 2 (step): gap in trajectory 1: step 2 is on line 4, so steps 3..3 are "
       "missing; got '4'"},
      {"step back", [](Table& t) { t.set(4, 1, "2"); },
       "line 6 column 2 (step): step out of order (line 5 has step 3) in trajectory 1: '2'"},
      {"repeated step", [](Table& t) { t.set(4, 1, "3"); },
       "line 6 column 2 (step): step out of order (line 5 has step 3)"},
      {"gap", [](Table& t) { t.rows.erase(t.rows.begin() + 5); },
       "line 7 column 2 (step): gap in trajectory 1: step 4 is on line 6, so steps 5..5 are "
       "missing; got '6'"},
      {"first step not 0", [](Table& t) { t.rows.erase(t.rows.begin() + 20); },
       "line 22 column 2 (step): trajectory 2 must start at step 0, got '1'"},
      {"not contiguous",
       [](Table& t) {
         // Trajectory 1 again after trajectory 2.
         auto r = t.rows[0];
         t.rows.insert(t.rows.begin() + 27, r);
       },
       "line 29 column 1 (traj): rows of one trajectory must be contiguous (sorted by traj, "
       "step); lines 2..21 already held trajectory '1'"},
      {"short row", [](Table& t) { t.rows[6].pop_back(); },
       "c.csv: line 8: 53 fields, header has 54"},
      {"long row", [](Table& t) { t.rows[6].push_back("0"); }, "line 8: 55 fields, header has 54"},
      {"no rows", [](Table& t) { t.rows.clear(); },
       "c.csv: no data rows after the header (empty cohort)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Table t = base;
    c.mutate(t);
    expect_error(t.text(), c.want);
  }
  expect_error("", "c.csv: empty file (no header line)");
  EXPECT_THROW(read_mimic_sepsis(kDir + "/none.csv"), Error);
  EXPECT_THROW(read_mimic_sepsis(kNormalised, {.max_steps = 0}), Error);
}

TEST(DataMimicSepsis, WarningsKeepTheData) {
  const Table base = Table::read(kNormalised).first(3);
  const int reward = base.col("r:reward"), icu = base.col("m:icustayid"),
            action = base.col("a:action");
  {  // 21 steps: trajectory 1 gets one more window, and its outcome moves to it.
    Table t = base;
    auto extra = t.rows[19];
    extra[1] = "20";
    t.set(19, reward, "0.0");
    t.rows.insert(t.rows.begin() + 20, extra);
    const MimicSepsisCohort c = read_text(t.text());
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_NE(c.warnings[0].find("c.csv: 1 trajectory longer than 20 steps (longest: traj 1 at "
                                 "line 2, 21 steps); kept"),
              std::string::npos)
        << c.warnings[0];
    EXPECT_EQ(c.dataset.episode_length(0), 21);
    EXPECT_EQ(read_text(t.text(), {.max_steps = 21}).warnings.size(), 0u);
  }
  {  // A last reward of 0: no outcome, so truncated rather than terminal.
    Table t = base;
    t.set(26, reward, "0.0");
    const MimicSepsisCohort c = read_text(t.text());
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_NE(c.warnings[0].find("1 trajectory end with r:reward 0 (no outcome; first at line 28)"),
              std::string::npos)
        << c.warnings[0];
    EXPECT_EQ(c.no_outcome, 1);
    EXPECT_EQ(c.dataset.truncated[26], 1);
    EXPECT_EQ(c.dataset.terminated[26], 0);
  }
  {  // Two ICU stays under one traj (a stay without a bloc-1 row joins the previous one).
    Table t = base;
    for (int i = 10; i < 20; ++i) t.set(i, icu, "999.0");
    const MimicSepsisCohort c = read_text(t.text());
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_NE(c.warnings[0].find("1 trajectory span more than one m:icustayid (first at line 2)"),
              std::string::npos)
        << c.warnings[0];
  }
  {  // An action whose vasopressor bin contradicts the dose column.
    Table t = base;
    const int a = std::stoi(t.rows[0][action]);
    t.rows[0][action] = std::to_string(a % 5 == 0 ? a + 1 : a - a % 5);
    const MimicSepsisCohort c = read_text(t.text());
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_NE(c.warnings[0].find("1 rows where a:action's vasopressor bin (0 = none) disagrees "
                                 "with o:max_dose_vaso"),
              std::string::npos)
        << c.warnings[0];
  }
  {  // Binary columns in neither coding.
    Table t = base;
    t.set(2, 5, "0.3");
    const MimicSepsisCohort c = read_text(t.text());
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_EQ(c.variant, "unknown");
    EXPECT_NE(c.warnings[0].find("1 neither; first of those at line 4"), std::string::npos)
        << c.warnings[0];
  }
}

TEST(DataMimicSepsis, SplitIsByPatient) {
  const MimicSepsisCohort c = read_mimic_sepsis(kNormalised);
  const Table t = Table::read(kNormalised);
  std::map<int64_t, int64_t> rows_of_traj;
  for (const auto& r : t.rows) ++rows_of_traj[std::stoll(r[0])];
  for (uint64_t seed : {0u, 1u, 7u}) {
    const Split s = split_episodes(c.dataset, {.seed = seed, .test_fraction = 0.2});
    EXPECT_EQ(s.test_episodes.size(), 8u);
    EXPECT_FALSE(s.overlapping);
    std::map<int64_t, int> set_of_traj;
    int64_t rows = 0;
    const std::vector<std::pair<const std::vector<int>*, const Dataset*>> sets = {
        {&s.train_episodes, &s.train},
        {&s.validation_episodes, &s.validation},
        {&s.test_episodes, &s.test}};
    for (int k = 0; k < 3; ++k) {
      const auto& [ids, data] = sets[k];
      ASSERT_EQ(data->num_episodes(), static_cast<int>(ids->size()));
      for (std::size_t j = 0; j < ids->size(); ++j) {
        const int64_t traj = c.traj_ids[(*ids)[j]];
        // No trajectory in two sets, and every row of it in its set.
        EXPECT_TRUE(set_of_traj.emplace(traj, k).second) << "traj " << traj << " seed " << seed;
        EXPECT_EQ(data->episode_length(static_cast<int>(j)), rows_of_traj[traj]);
        EXPECT_TRUE(data->episode(static_cast<int>(j)).observations ==
                    c.dataset.episode((*ids)[j]).observations);
        rows += data->episode_length(static_cast<int>(j));
      }
    }
    EXPECT_EQ(set_of_traj.size(), 40u);
    EXPECT_EQ(rows, c.dataset.num_transitions());
    // Seeded: the same seed gives the same patients.
    EXPECT_EQ(split_episodes(c.dataset, {.seed = seed, .test_fraction = 0.2}).test_episodes,
              s.test_episodes);
  }
}

TEST(DataMimicSepsis, LoadDatasetDetectsTheHeader) {
  EXPECT_EQ(detect_format_for_reading(kNormalised), DatasetFormat::kMimicSepsis);
  EXPECT_EQ(detect_format_for_reading(kRaw), DatasetFormat::kMimicSepsis);
  EXPECT_EQ(parse_format("mimic-sepsis"), DatasetFormat::kMimicSepsis);
  EXPECT_THROW(parse_format("mimic"), Error);
  EXPECT_FALSE(is_mimic_sepsis_header("episode,t,obs_0,action,reward,terminated,truncated"));
  EXPECT_TRUE(is_mimic_sepsis_header("traj,step,o:HR,a:action,r:reward"));
  testing::expect_same_dataset(load_dataset(kNormalised), read_mimic_sepsis(kNormalised).dataset);
  const Dataset full = load_dataset(
      kNormalised, {.mimic_sepsis = {.task = MimicSepsisTask::kFull25}, .print_warnings = false});
  EXPECT_EQ(full.num_actions, 25);
  // A renamed file is read with --format.
  TempDir tmp;
  fs::copy_file(kNormalised, tmp / "cohort.txt");
  EXPECT_THROW(load_dataset(tmp / "cohort.txt"), Error);
  EXPECT_EQ(load_dataset(tmp / "cohort.txt", {.format = DatasetFormat::kMimicSepsis}).obs_dim(),
            46);
}

TEST(DataMimicSepsisCli, InfoAndConvert) {
  const auto info = run_command(cli() + " data info " + quoted_path(kNormalised));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("(mimic-sepsis)"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("episodes:      40\n"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("discrete, 5 actions"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("cohort:        normalised file; 16 died (r = -1), 24 survived"),
            std::string::npos)
      << info.output;
  const auto json = run_command(cli() + " data info --json --task full25 " + quoted_path(kRaw));
  ASSERT_EQ(json.exit_code, 0) << json.output;
  const nlohmann::json j = nlohmann::json::parse(json.output);
  EXPECT_EQ(j["format"], "mimic-sepsis");
  EXPECT_EQ(j["num_actions"], 25);
  EXPECT_EQ(j["obs_dim"], 45);
  EXPECT_EQ(j["mimic_sepsis"]["variant"], "raw");
  EXPECT_EQ(j["mimic_sepsis"]["features"].size(), 45u);

  TempDir tmp;
  for (const char* out : {"c.hdf5", "c.csv", "c-v0"}) {
    const auto r = run_command(cli() + " data convert --task full25 " + quoted_path(kNormalised) +
                               " " + quoted_path(tmp / out));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    testing::expect_same_dataset(
        load_dataset(tmp / out),
        read_mimic_sepsis(kNormalised, {.task = MimicSepsisTask::kFull25}).dataset);
  }
  // --task on a file that is not a cohort, an unknown task: one-line errors, exit 2.
  const auto not_cohort =
      run_command(cli() + " data info --task vaso5 " + quoted_path(tmp / "c.csv"));
  EXPECT_EQ(not_cohort.exit_code, 2) << not_cohort.output;
  EXPECT_NE(not_cohort.output.find("apply to mimic-sepsis cohorts, this is csv"), std::string::npos)
      << not_cohort.output;
  const auto bad_task = run_command(cli() + " data info --task vaso4 " + quoted_path(kNormalised));
  EXPECT_EQ(bad_task.exit_code, 2) << bad_task.output;
  EXPECT_NE(bad_task.output.find("--task: unknown value 'vaso4' (expected vaso5 or full25)"),
            std::string::npos)
      << bad_task.output;
  // A bad cohort: exit 2, nothing written, an existing output untouched.
  Table t = Table::read(kNormalised).first(2);
  t.set(3, t.col("o:HR"), "");
  testing::write_file(tmp / "bad.csv", t.text());
  testing::write_file(tmp / "keep.hdf5", "previous contents");
  for (const char* out : {"new.hdf5", "keep.hdf5", "new-v0"}) {
    const auto r = run_command(cli() + " data convert " + quoted_path(tmp / "bad.csv") + " " +
                               quoted_path(tmp / out));
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_EQ(r.output, "batchirl: error: " + (tmp / "bad.csv").string() +
                            ": line 5 column 13 (o:HR): empty field (pandas writes NaN as an "
                            "empty field): ''\n");
  }
  EXPECT_FALSE(fs::exists(tmp / "new.hdf5"));
  EXPECT_FALSE(fs::exists(tmp / "new-v0"));
  EXPECT_EQ(testing::read_file(tmp / "keep.hdf5"), "previous contents");
  // Warnings go to stderr, one line each, and the command succeeds.
  Table w = Table::read(kNormalised).first(2);
  w.rows.back()[w.col("r:reward")] = "0.0";
  testing::write_file(tmp / "warn.csv", w.text());
  const auto warned = run_command(cli() + " data info " + quoted_path(tmp / "warn.csv"));
  EXPECT_EQ(warned.exit_code, 0) << warned.output;
  EXPECT_NE(warned.output.find("batchirl: warning: " + (tmp / "warn.csv").string() +
                               ": 1 trajectory end with r:reward 0"),
            std::string::npos)
      << warned.output;
}

// The cohort goes through the batch pipeline as it is (load_dataset detects it), and the run's
// test set is whole patients.
TEST(DataMimicSepsisCli, IrlReadsTheCohortAndHoldsOutPatients) {
  TempDir tmp;
  testing::write_file(tmp / "short.toml",
                      "test_fraction = 0.2\n[tril]\nmax_iterations = 200\neval_every = 100\n");
  const auto r =
      run_command(cli() + " irl --data " + quoted_path(kNormalised) + " --method bc --config " +
                  quoted_path(tmp / "short.toml") + " --out " + quoted_path(tmp / "run"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json result =
      nlohmann::json::parse(testing::read_file(tmp / "run" / "result.json"));
  EXPECT_EQ(result["env_id"], "mimic-sepsis-vaso5");
  const auto test = result["test_episodes"].get<std::vector<int>>();
  const auto train = result["train_episodes"].get<std::vector<int>>();
  const auto validation = result["validation_episodes"].get<std::vector<int>>();
  EXPECT_EQ(test.size(), 8u);
  std::set<int> all(test.begin(), test.end());
  all.insert(train.begin(), train.end());
  all.insert(validation.begin(), validation.end());
  EXPECT_EQ(all.size(), 40u);  // disjoint and covering: every patient in exactly one set
  EXPECT_FALSE(result["test_top1"].is_null());
}

}  // namespace
}  // namespace batchirl
