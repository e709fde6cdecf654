#include "batchirl/env/reference_replay.h"

#include <fmt/ranges.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <string_view>
#include <utility>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/env/acrobot.h"

namespace batchirl {
namespace {

std::vector<std::string_view> split(std::string_view line, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    std::size_t pos = line.find(sep, start);
    out.push_back(line.substr(start, pos == std::string_view::npos ? pos : pos - start));
    if (pos == std::string_view::npos) return out;
    start = pos + 1;
  }
}

// Column indices of a reference file, resolved against the env's widths.
struct Columns {
  int t = -1, action = -1, reward = -1, terminated = -1, truncated = -1;
  std::vector<int> state, next_state, obs, next_obs;  // obs/next_obs empty when absent
};

// Finds the columns prefix0..prefix{n-1}; the file must have exactly those with this prefix.
std::vector<int> vector_columns(const std::map<std::string, int, std::less<>>& index,
                                const std::string& prefix, int width, bool optional,
                                const std::string& where, const std::string& env_id) {
  int present = 0;
  for (const auto& [name, col] : index) {
    if (name.size() > prefix.size() && name.compare(0, prefix.size(), prefix) == 0 &&
        name.find_first_not_of("0123456789", prefix.size()) == std::string::npos) {
      ++present;
    }
  }
  if (present == 0 && optional) return {};
  std::vector<int> cols;
  for (int i = 0; i < width; ++i) {
    auto it = index.find(prefix + std::to_string(i));
    require(it != index.end(), "{}: missing column '{}{}' ({} has {} {}* values)", where, prefix, i,
            env_id, width, prefix);
    cols.push_back(it->second);
  }
  require(present == width, "{}: {} '{}*' columns, but {} has width {}", where, present, prefix,
          env_id, width);
  return cols;
}

Columns resolve_columns(std::string_view header, const EnvSpec& spec, const std::string& where) {
  std::map<std::string, int, std::less<>> index;
  const auto names = split(header, ',');
  for (std::size_t i = 0; i < names.size(); ++i) {
    require(!names[i].empty(), "{}: empty column name at position {}", where, i + 1);
    bool fresh = index.emplace(std::string(names[i]), static_cast<int>(i)).second;
    require(fresh, "{}: duplicate column '{}'", where, names[i]);
  }
  auto scalar = [&](const char* name) {
    auto it = index.find(name);
    require(it != index.end(), "{}: missing column '{}'", where, name);
    return it->second;
  };
  Columns c;
  c.t = scalar("t");
  c.action = scalar("action");
  c.reward = scalar("reward");
  c.terminated = scalar("terminated");
  c.truncated = scalar("truncated");
  c.state = vector_columns(index, "state_", spec.state_dim, false, where, spec.id);
  c.next_state = vector_columns(index, "next_state_", spec.state_dim, false, where, spec.id);
  c.obs = vector_columns(index, "obs_", spec.obs_dim, true, where, spec.id);
  c.next_obs = vector_columns(index, "next_obs_", spec.obs_dim, true, where, spec.id);
  return c;
}

// One data row's fields, parsed strictly (the whole field must be the number).
class Row {
 public:
  Row(std::vector<std::string_view> fields, const std::vector<std::string_view>& names,
      std::string where)
      : fields_(std::move(fields)), names_(names), where_(std::move(where)) {}

  double number(int col) const {
    std::string_view f = fields_[col];
    double v = 0;
    auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    require(!f.empty() && ec == std::errc() && end == f.data() + f.size(),
            "{}: column '{}': '{}' is not a number", where_, names_[col], f);
    // A reference trajectory is finite: NaN or inf is a malformed file (exit 2), not a mismatch.
    require(std::isfinite(v), "{}: column '{}': '{}' is not a finite number", where_, names_[col],
            f);
    return v;
  }
  int integer(int col) const {
    std::string_view f = fields_[col];
    int v = 0;
    auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    require(!f.empty() && ec == std::errc() && end == f.data() + f.size(),
            "{}: column '{}': '{}' is not an integer", where_, names_[col], f);
    return v;
  }
  bool boolean(int col) const {
    std::string_view f = fields_[col];
    require(f == "0" || f == "1", "{}: column '{}': '{}' is not 0 or 1", where_, names_[col], f);
    return f == "1";
  }
  std::vector<double> numbers(const std::vector<int>& cols) const {
    std::vector<double> out;
    for (int c : cols) out.push_back(number(c));
    return out;
  }

 private:
  std::vector<std::string_view> fields_;
  const std::vector<std::string_view>& names_;
  std::string where_;
};

bool same_bits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

// The values as float32 if every one is exactly a float32, else nullopt.
std::optional<std::vector<float>> as_float32(const std::vector<double>& values) {
  std::vector<float> out;
  for (double v : values) {
    const float f = static_cast<float>(v);
    if (!same_bits(static_cast<double>(f), v)) return std::nullopt;
    out.push_back(f);
  }
  return out;
}

}  // namespace

ReplayReport replay_reference_csv(Env& env, const std::string& path, std::size_t max_reported) {
  const EnvSpec& spec = env.spec();
  const std::string text = read_text_file(path);
  std::vector<std::string_view> lines = split(text, '\n');
  for (auto& l : lines) {
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
  }
  while (!lines.empty() && lines.back().empty()) lines.pop_back();  // trailing newline(s)
  require(!lines.empty(), "{}: empty file (expected a header line)", path);

  const std::vector<std::string_view> names = split(lines[0], ',');
  const Columns cols = resolve_columns(lines[0], spec, fmt::format("{}: line 1", path));
  auto* acrobot = dynamic_cast<Acrobot*>(&env);

  ReplayReport report;
  for (std::size_t li = 1; li < lines.size(); ++li) {
    const std::string where = fmt::format("{}: line {}", path, li + 1);
    std::vector<std::string_view> fields = split(lines[li], ',');
    require(fields.size() == names.size(), "{}: {} fields, the header has {}", where, fields.size(),
            names.size());
    const Row row(std::move(fields), names, where);

    const int t = row.integer(cols.t);
    require(t >= 0, "{}: column 't': {} is negative", where, t);
    const int action = row.integer(cols.action);
    require(action >= 0 && action < spec.num_actions,
            "{}: column 'action': {} is out of range [0, {}) for {}", where, action,
            spec.num_actions, spec.id);
    const std::vector<double> state = row.numbers(cols.state);
    const std::vector<double> next_state = row.numbers(cols.next_state);
    const double reward = row.number(cols.reward);
    const bool terminated = row.boolean(cols.terminated);
    const bool truncated = row.boolean(cols.truncated);
    const std::vector<double> obs = row.numbers(cols.obs);
    const std::vector<double> next_obs = row.numbers(cols.next_obs);

    std::vector<std::string> diffs;
    auto compare = [&](const std::string& name, double got, double want) {
      if (!same_bits(got, want))
        diffs.push_back(fmt::format("{} = {} (expected {})", name, got, want));
    };
    auto compare_obs = [&](const char* prefix, const std::vector<double>& want) {
      const auto got = env.observation();
      for (std::size_t i = 0; i < want.size(); ++i) {
        compare(fmt::format("{}{}", prefix, i), static_cast<double>(got[i]), want[i]);
      }
    };

    // An Acrobot start that is all float32 may have been stored as float32 (reset's draws, obs
    // cos/sin in float32) or as float64 (hand-picked edge starts); the file does not say which, so
    // obs at t=0 may match either. The next state is the same both ways.
    env.set_state(state, t);
    compare_obs("obs_", obs);
    if (auto state32 = acrobot && t == 0 ? as_float32(state) : std::nullopt) {
      const std::vector<std::string> float64_diffs = std::exchange(diffs, {});
      acrobot->set_state_float32(*state32, t);
      compare_obs("obs_", obs);
      if (!float64_diffs.empty() && !diffs.empty()) diffs = float64_diffs;
      if (float64_diffs.empty()) diffs.clear();
    }
    const StepResult r = env.step(action);
    const auto got_state = env.state();
    for (std::size_t i = 0; i < next_state.size(); ++i) {
      compare(fmt::format("next_state_{}", i), got_state[i], next_state[i]);
    }
    compare("reward", r.reward, reward);
    if (r.terminated != terminated) diffs.push_back(fmt::format("terminated = {:d}", r.terminated));
    if (r.truncated != truncated) diffs.push_back(fmt::format("truncated = {:d}", r.truncated));
    compare_obs("next_obs_", next_obs);

    ++report.rows_checked;
    if (!diffs.empty()) {
      ++report.mismatches;
      if (report.first_mismatches.size() < max_reported) {
        report.first_mismatches.push_back(fmt::format("line {} (t={}, action {}): {}", li + 1, t,
                                                      action, fmt::join(diffs, ", ")));
      }
    }
  }
  require(report.rows_checked > 0, "{}: no data rows after the header", path);
  return report;
}

ReplayReport replay_reference_csv(const std::string& env_id, const std::string& path,
                                  std::size_t max_reported) {
  auto env = make_env(env_id);
  return replay_reference_csv(*env, path, max_reported);
}

}  // namespace batchirl
