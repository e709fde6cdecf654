#include "batchirl/data/mimic_sepsis_io.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <unordered_map>

#include "batchirl/core/error.h"
#include "batchirl/data/csv_io.h"
#include "batchirl/data/validation.h"

namespace batchirl {

namespace fs = std::filesystem;

namespace {

constexpr int kNumFeatures = static_cast<int>(kMimicSepsisFeatures.size());
constexpr int kFullActions = 25;
constexpr int kVasoBins = 5;

// Feature indices the checks read (positions in kMimicSepsisFeatures).
constexpr int kGender = 0, kMechvent = 1, kMaxDoseVaso = 2, kReAdmission = 3;
constexpr int kInput4Hourly = 44;
static_assert(kMimicSepsisFeatures[kGender] == "gender" &&
              kMimicSepsisFeatures[kMechvent] == "mechvent" &&
              kMimicSepsisFeatures[kMaxDoseVaso] == "max_dose_vaso" &&
              kMimicSepsisFeatures[kReAdmission] == "re_admission" &&
              kMimicSepsisFeatures[kInput4Hourly] == "input_4hourly");

// In the normalised file a zero vasopressor dose is log(0 − 0.5 + 0.6) = log(0.1): the binary
// coding subtracts 0.5, then sepsis_cohort.py takes log(x + 0.6) of that column. A nonzero dose d
// lies log(1 + 10 d) above it, so the tolerance only absorbs float32 rounding.
constexpr double kLogPointOne = -2.302585092994046;
constexpr double kZeroDoseTolerance = 1e-5;

// Reads a file in large blocks and hands out its lines, so a 250k-row cohort is neither read
// line by line through iostreams nor held in memory twice.
class LineReader {
 public:
  LineReader(const fs::path& path, const std::string& src) : src_(src), buf_(1 << 22) {
    file_ = std::fopen(path.c_str(), "rb");
    require(file_ != nullptr, "{}: cannot open: {}", src, std::strerror(errno));
  }
  ~LineReader() { std::fclose(file_); }
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // The next line without its '\n' (and a trailing '\r'); false at the end of the file.
  bool next(std::string_view& line) {
    while (true) {
      const char* start = buf_.data() + begin_;
      const void* nl = std::memchr(start, '\n', end_ - begin_);
      if (nl != nullptr) {
        const std::size_t len = static_cast<const char*>(nl) - start;
        line = std::string_view(start, len);
        begin_ += len + 1;
        return finish(line);
      }
      if (eof_) {
        if (begin_ == end_) return false;
        line = std::string_view(start, end_ - begin_);
        begin_ = end_;
        return finish(line);
      }
      fill();
    }
  }
  int64_t line_no() const { return line_no_; }

 private:
  bool finish(std::string_view& line) {
    ++line_no_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
  }
  void fill() {
    // Keep the unfinished line, move it to the front, grow only for a line longer than the buffer.
    std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
    if (end_ == buf_.size()) buf_.resize(buf_.size() * 2);
    const std::size_t got = std::fread(buf_.data() + end_, 1, buf_.size() - end_, file_);
    if (got == 0) {
      require(!std::ferror(file_), "{}: read error: {}", src_, std::strerror(errno));
      eof_ = true;
    }
    end_ += got;
  }

  const std::string& src_;
  std::FILE* file_ = nullptr;
  std::vector<char> buf_;
  std::size_t begin_ = 0, end_ = 0;
  bool eof_ = false;
  int64_t line_no_ = 0;
};

enum class Role { kTraj, kStep, kMeta, kFeature, kAction, kReward };
struct Column {
  Role role;
  int index = 0;  // meta or feature index
};

// Where a field sits, for one-line errors in csv_io's form.
struct CohortCursor {
  const std::string& file;
  int64_t line;
  const std::vector<std::string>& names;
  [[noreturn]] void bad(std::size_t col, std::string_view text, std::string_view what) const {
    fail("{}: line {} column {} ({}): {} '{}'", file, line, col + 1, names[col], what, text);
  }
};

[[noreturn]] void bad_number(std::string_view s, std::size_t col, const CohortCursor& at) {
  if (s.empty()) at.bad(col, s, "empty field (pandas writes NaN as an empty field):");
  at.bad(col, s, "cannot parse as a number:");
}

double parse_cohort_double(std::string_view s, std::size_t col, const CohortCursor& at) {
  double v = 0;
  const char* first = s.data() + (!s.empty() && s.front() == '+' ? 1 : 0);
  const auto [ptr, ec] = std::from_chars(first, s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) bad_number(s, col, at);
  if (!std::isfinite(v)) at.bad(col, s, "value is not finite:");
  return v;
}

// Parsed straight to float32 (correctly rounded, no double rounding through float64).
float parse_cohort_float(std::string_view s, std::size_t col, const CohortCursor& at) {
  float v = 0;
  const char* first = s.data() + (!s.empty() && s.front() == '+' ? 1 : 0);
  const auto [ptr, ec] = std::from_chars(first, s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range && ptr == s.data() + s.size()) {
    // Underflow rounds to zero or a subnormal like any float32 conversion; overflow is an error.
    const double d = parse_cohort_double(s, col, at);
    if (std::fabs(d) < 1.0) return static_cast<float>(d);
    at.bad(col, s, "value is outside the float32 range:");
  }
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) bad_number(s, col, at);
  if (!std::isfinite(v)) at.bad(col, s, "value is not finite:");
  return v;
}

// An integer written as "12" or, by a float column in pandas, as "12.0".
int64_t parse_integer(std::string_view s, std::size_t col, const CohortCursor& at) {
  int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (!s.empty() && ec == std::errc() && ptr == s.data() + s.size()) return v;
  const double d = parse_cohort_double(s, col, at);
  if (d != std::floor(d) || std::fabs(d) > 9.0e15) at.bad(col, s, "expected an integer, got");
  return static_cast<int64_t>(d);
}

// Counts rows with a property and remembers the first, for one warning line per kind.
struct Tally {
  int64_t count = 0;
  int64_t first_line = 0;
  void add(int64_t line) {
    if (count++ == 0) first_line = line;
  }
};

// Per trajectory while its rows are read.
struct OpenTrajectory {
  int64_t traj = 0;
  int64_t first_line = 0;
  int64_t last_line = 0;
  int64_t last_step = 0;
  double last_reward = 0;
  double icustay = 0;
  bool several_icustays = false;
};

}  // namespace

std::vector<std::string> mimic_sepsis_columns() {
  std::vector<std::string> out = {"traj", "step"};
  for (std::string_view m : kMimicSepsisMeta) out.push_back("m:" + std::string(m));
  for (std::string_view f : kMimicSepsisFeatures) out.push_back("o:" + std::string(f));
  out.push_back("a:action");
  out.push_back("r:reward");
  return out;
}

void validate(const MimicSepsisSettings& settings) {
  require(settings.max_steps >= 1, "max_steps must be >= 1, got {}", settings.max_steps);
}

int mimic_sepsis_num_actions(MimicSepsisTask task) {
  return task == MimicSepsisTask::kVaso5 ? kVasoBins : kFullActions;
}

namespace {

// kMimicSepsisFeatures indices a task observes, in order.
std::vector<int> kept_features(const MimicSepsisSettings& settings) {
  std::vector<int> out;
  for (int j = 0; j < kNumFeatures; ++j) {
    const bool dose =
        j == kMaxDoseVaso || (j == kInput4Hourly && settings.task == MimicSepsisTask::kFull25);
    if (!dose || settings.keep_dose_features) out.push_back(j);
  }
  return out;
}

}  // namespace

std::vector<std::string> mimic_sepsis_feature_names(const MimicSepsisSettings& settings) {
  std::vector<std::string> out;
  for (int j : kept_features(settings)) out.emplace_back(kMimicSepsisFeatures[j]);
  return out;
}

bool is_mimic_sepsis_header(std::string_view header_line) {
  bool traj = false, tagged = false;
  for (std::string_view f : split_csv_fields(header_line)) {
    if (f == "traj") traj = true;
    if (f.starts_with("o:") || f == "a:action" || f == "r:reward") tagged = true;
  }
  return traj && tagged;
}

std::string read_first_line(const fs::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return "";
  std::string buf(1 << 20, '\0');
  buf.resize(std::fread(buf.data(), 1, buf.size(), f));
  std::fclose(f);
  if (buf.starts_with("\xEF\xBB\xBF")) buf.erase(0, 3);
  const std::size_t nl = buf.find('\n');
  if (nl != std::string::npos) buf.resize(nl);
  if (!buf.empty() && buf.back() == '\r') buf.pop_back();
  return buf;
}

MimicSepsisCohort read_mimic_sepsis(const fs::path& path, const MimicSepsisSettings& settings) {
  const std::string src = path.string();
  validate(settings);
  std::error_code fs_error;
  require(fs::is_regular_file(path, fs_error), "{}: no such file", src);
  LineReader reader(path, src);

  // Header: exactly the 54 columns, in any order.
  std::string_view line;
  require(reader.next(line), "{}: empty file (no header line)", src);
  if (line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);
  const std::vector<std::string> expected = mimic_sepsis_columns();
  std::map<std::string, Column, std::less<>> known;
  known.emplace("traj", Column{Role::kTraj});
  known.emplace("step", Column{Role::kStep});
  for (int i = 0; i < 3; ++i) known.emplace(expected[2 + i], Column{Role::kMeta, i});
  for (int j = 0; j < kNumFeatures; ++j) known.emplace(expected[5 + j], Column{Role::kFeature, j});
  known.emplace("a:action", Column{Role::kAction});
  known.emplace("r:reward", Column{Role::kReward});

  std::vector<std::string> names;
  std::vector<Column> columns;
  std::map<std::string, std::size_t> seen_names;
  for (std::string_view f : split_csv_fields(line)) {
    const std::string name(f);
    const std::size_t col = names.size();
    if (auto [it, fresh] = seen_names.emplace(name, col); !fresh) {
      fail("{}: line 1 column {}: duplicate column '{}' (also column {})", src, col + 1, name,
           it->second + 1);
    }
    const auto it = known.find(name);
    if (it == known.end()) {
      const bool index = name.empty() || name.starts_with("Unnamed");
      fail("{}: line 1 column {}: unexpected column '{}'{}", src, col + 1, name,
           index
               ? " (a pandas index? the pipeline writes with index=False)"
               : " (a mimic_sepsis file has exactly traj, step, 3 m:, 47 o:, a:action, r:reward)");
    }
    names.push_back(name);
    columns.push_back(it->second);
  }
  std::vector<std::string> missing;
  for (const std::string& name : expected) {
    if (!seen_names.contains(name)) missing.push_back(name);
  }
  if (!missing.empty()) {
    const std::size_t shown = std::min<std::size_t>(missing.size(), 8);
    fail("{}: line 1: header lacks {} column{}: {}{}", src, missing.size(),
         missing.size() == 1 ? "" : "s",
         fmt::join(missing.begin(), missing.begin() + static_cast<std::ptrdiff_t>(shown), ", "),
         shown < missing.size() ? ", ..." : "");
  }

  const std::vector<int> kept = kept_features(settings);
  std::vector<int> out_index(kNumFeatures, -1);  // feature -> observation column, -1 if dropped
  for (std::size_t k = 0; k < kept.size(); ++k) out_index[kept[k]] = static_cast<int>(k);
  const int d = static_cast<int>(kept.size());
  const std::size_t ncols = names.size();
  std::size_t c_reward = 0;
  for (std::size_t c = 0; c < ncols; ++c) {
    if (columns[c].role == Role::kReward) c_reward = c;
  }

  MimicSepsisCohort out;
  Dataset& ds = out.dataset;
  std::vector<float> obs;
  std::vector<int32_t> full_actions;
  obs.reserve(static_cast<std::size_t>(d) * 1024);
  std::unordered_map<int64_t, std::pair<int64_t, int64_t>> closed;  // traj -> first/last line
  std::optional<OpenTrajectory> open;
  Tally long_trajectories, several_icustays, no_outcome;
  int64_t longest = 0, longest_traj = 0, longest_line = 0;
  // Binary-coding and dose checks, counted for both codings until the variant is known.
  Tally coded_neither, coded_normalised, coded_raw;
  Tally vaso_mismatch_normalised, vaso_mismatch_raw, fluid_mismatch_raw;

  auto close_trajectory = [&] {
    const OpenTrajectory& t = *open;
    const int64_t n = static_cast<int64_t>(ds.rewards.size());
    const int64_t length = n - ds.episode_starts.back();
    ds.episode_starts.push_back(n);
    if (t.last_reward != 0) {
      ds.terminated.back() = 1;  // death (−1) or discharge (+1): absorbing
      (t.last_reward < 0 ? out.died : out.survived) += 1;
    } else {
      ds.truncated.back() = 1;  // no outcome recorded: the stay goes on beyond the file
      ++out.no_outcome;
      no_outcome.add(t.last_line);
    }
    if (length > settings.max_steps) {
      long_trajectories.add(t.first_line);
      if (length > longest) {
        longest = length;
        longest_traj = t.traj;
        longest_line = t.first_line;
      }
    }
    if (t.several_icustays) several_icustays.add(t.first_line);
    closed.emplace(t.traj, std::pair{t.first_line, t.last_line});
  };

  std::array<float, kNumFeatures> feature{};
  while (reader.next(line)) {
    const int64_t line_no = reader.line_no();
    if (trim_csv_field(line).empty()) continue;
    const CohortCursor at{src, line_no, names};
    int64_t traj = 0, step = 0, action = 0;
    double reward = 0, icustay = 0;
    std::size_t pos = 0, col = 0;
    std::size_t c_step = 0, c_traj = 0;
    while (true) {
      const std::size_t comma = line.find(',', pos);
      const std::size_t stop = comma == std::string_view::npos ? line.size() : comma;
      if (col < ncols) {
        const std::string_view f = trim_csv_field(line.substr(pos, stop - pos));
        const Column& c = columns[col];
        switch (c.role) {
          case Role::kTraj:
            traj = parse_integer(f, col, at);
            c_traj = col;
            break;
          case Role::kStep:
            step = parse_integer(f, col, at);
            c_step = col;
            break;
          case Role::kMeta: {
            const double v = parse_cohort_double(f, col, at);
            if (c.index == 2) icustay = v;
            break;
          }
          case Role::kFeature:
            feature[c.index] = parse_cohort_float(f, col, at);
            break;
          case Role::kAction:
            action = parse_integer(f, col, at);
            if (action < 0 || action >= kFullActions) {
              at.bad(col, f,
                     "a:action must be an integer in 0..24 ((fluid bin)·5 + vaso bin), got");
            }
            break;
          case Role::kReward:
            reward = parse_cohort_double(f, col, at);
            if (reward != 0 && reward != 1 && reward != -1) {
              at.bad(col, f, "r:reward must be -1, 0 or 1, got");
            }
            break;
        }
      }
      ++col;
      if (comma == std::string_view::npos) break;
      pos = comma + 1;
    }
    require(col == ncols, "{}: line {}: {} fields, header has {}", src, line_no, col, ncols);

    // Trajectory structure: contiguous rows, steps 0, 1, 2, ..., the outcome on the last row.
    if (open && traj == open->traj) {
      if (step != open->last_step + 1) {
        const std::string what =
            step <= open->last_step
                ? fmt::format("step out of order (line {} has step {}) in trajectory {}:",
                              open->last_line, open->last_step, traj)
                : fmt::format(
                      "gap in trajectory {}: step {} is on line {}, so steps {}..{} are "
                      "missing; got",
                      traj, open->last_step, open->last_line, open->last_step + 1, step - 1);
        at.bad(c_step, fmt::format("{}", step), what);
      }
      if (open->last_reward != 0) {
        fail(
            "{}: line {} column {} (r:reward): reward {} before the last row of trajectory {} "
            "(line {} continues it); the outcome belongs on the last row only",
            src, open->last_line, c_reward + 1, open->last_reward, traj, line_no);
      }
      if (icustay != open->icustay) open->several_icustays = true;
      open->last_step = step;
      open->last_line = line_no;
      open->last_reward = reward;
    } else {
      if (open) close_trajectory();
      if (auto it = closed.find(traj); it != closed.end()) {
        at.bad(c_traj, fmt::format("{}", traj),
               fmt::format("rows of one trajectory must be contiguous (sorted by traj, step); "
                           "lines {}..{} already held trajectory",
                           it->second.first, it->second.second));
      }
      if (step != 0) {
        at.bad(c_step, fmt::format("{}", step),
               fmt::format("trajectory {} must start at step 0, got", traj));
      }
      open = OpenTrajectory{.traj = traj,
                            .first_line = line_no,
                            .last_line = line_no,
                            .last_step = 0,
                            .last_reward = reward,
                            .icustay = icustay};
      out.traj_ids.push_back(traj);
      out.icustay_ids.push_back(static_cast<int64_t>(icustay));
    }

    // The binary columns tell the normalised file (±0.5) from the raw one (0/1).
    bool normalised = true, raw = true;
    for (int j : {kGender, kMechvent, kReAdmission}) {
      const float v = feature[j];
      normalised = normalised && (v == -0.5f || v == 0.5f);
      raw = raw && (v == 0.0f || v == 1.0f);
    }
    if (normalised) coded_normalised.add(line_no);
    if (raw) coded_raw.add(line_no);
    if (!normalised && !raw) coded_neither.add(line_no);
    const bool no_vaso = action % kVasoBins == 0, no_fluid = action / kVasoBins == 0;
    const float dose = feature[kMaxDoseVaso];
    if (no_vaso != (std::fabs(dose - kLogPointOne) <= kZeroDoseTolerance)) {
      vaso_mismatch_normalised.add(line_no);
    }
    if (no_vaso != (dose == 0.0f)) vaso_mismatch_raw.add(line_no);
    if (no_fluid != (feature[kInput4Hourly] == 0.0f)) fluid_mismatch_raw.add(line_no);

    for (int j : kept) obs.push_back(feature[j]);
    full_actions.push_back(static_cast<int32_t>(action));
    ds.rewards.push_back(reward);
    ds.terminated.push_back(0);
    ds.truncated.push_back(0);
  }
  require(open.has_value(), "{}: no data rows after the header (empty cohort)", src);
  close_trajectory();

  // Dataset: observations as read; s′ the next row within the trajectory, s itself on the last.
  const int64_t n = static_cast<int64_t>(ds.rewards.size());
  ds.env_id = "mimic-sepsis-" + enum_name(settings.task);
  ds.action_kind = ActionKind::kDiscrete;
  ds.num_actions = mimic_sepsis_num_actions(settings.task);
  ds.observations = Eigen::Map<RowMatrixF>(obs.data(), n, d);
  ds.next_observations.resize(n, d);
  if (n > 1) ds.next_observations.topRows(n - 1) = ds.observations.bottomRows(n - 1);
  for (int e = 0; e < ds.num_episodes(); ++e) {
    const int64_t last = ds.episode_end(e) - 1;
    ds.next_observations.row(last) = ds.observations.row(last);
  }
  ds.actions = std::move(full_actions);
  if (settings.task == MimicSepsisTask::kVaso5) {
    for (int32_t& a : ds.actions) a %= kVasoBins;
  }
  out.feature_names = mimic_sepsis_feature_names(settings);
  validate(ds, src);

  // Warnings: readable but unexpected data, kept as read.
  auto& warn = out.warnings;
  if (long_trajectories.count > 0) {
    warn.push_back(fmt::format(
        "{}: {} trajector{} longer than {} steps (longest: traj {} at line {}, {} steps); kept",
        src, long_trajectories.count, long_trajectories.count == 1 ? "y" : "ies",
        settings.max_steps, longest_traj, longest_line, longest));
  }
  if (several_icustays.count > 0) {
    warn.push_back(fmt::format(
        "{}: {} trajector{} span more than one m:icustayid (first at line {}): traj is "
        "cumsum(bloc == 1), so a stay without a bloc-1 row joins the one before; kept as one",
        src, several_icustays.count, several_icustays.count == 1 ? "y" : "ies",
        several_icustays.first_line));
  }
  if (no_outcome.count > 0) {
    warn.push_back(fmt::format(
        "{}: {} trajector{} end with r:reward 0 (no outcome; first at line {}): stored as "
        "truncated, not terminal",
        src, no_outcome.count, no_outcome.count == 1 ? "y" : "ies", no_outcome.first_line));
  }
  if (coded_normalised.count == n) {
    out.variant = "normalised";
  } else if (coded_raw.count == n) {
    out.variant = "raw";
  } else {
    out.variant = "unknown";
    warn.push_back(fmt::format(
        "{}: o:gender, o:mechvent, o:re_admission are coded neither ±0.5 (normalised file) nor 0/1 "
        "(_RAW_ file) throughout ({} rows normalised, {} raw, {} neither; first of those at line "
        "{}); dose checks skipped",
        src, coded_normalised.count, coded_raw.count, coded_neither.count,
        coded_neither.count > 0                    ? coded_neither.first_line
        : coded_normalised.count < coded_raw.count ? coded_normalised.first_line
                                                   : coded_raw.first_line));
  }
  const Tally* vaso = out.variant == "normalised" ? &vaso_mismatch_normalised
                      : out.variant == "raw"      ? &vaso_mismatch_raw
                                                  : nullptr;
  if (vaso != nullptr && vaso->count > 0) {
    warn.push_back(fmt::format(
        "{}: {} rows where a:action's vasopressor bin (0 = none) disagrees with o:max_dose_vaso "
        "(zero dose exactly when the bin is 0; first at line {})",
        src, vaso->count, vaso->first_line));
  }
  if (out.variant == "raw" && fluid_mismatch_raw.count > 0) {
    warn.push_back(fmt::format(
        "{}: {} rows where a:action's fluid bin (0 = none) disagrees with o:input_4hourly (first "
        "at line {})",
        src, fluid_mismatch_raw.count, fluid_mismatch_raw.first_line));
  }
  return out;
}

}  // namespace batchirl
