#include "batchirl/data/csv_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string_view>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/validation.h"

namespace batchirl {

std::string_view trim_csv_field(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t'))
    s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

std::vector<std::string_view> split_csv_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t pos = 0;
  while (true) {
    const std::size_t comma = line.find(',', pos);
    out.push_back(
        trim_csv_field(line.substr(pos, comma == std::string_view::npos ? comma : comma - pos)));
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  return out;
}

namespace {

// Where a field sits, for error messages.
struct Cursor {
  const std::string& file;
  int64_t line;
  const std::vector<std::string>& names;
  [[noreturn]] void bad(std::size_t col, std::string_view text, std::string_view what) const {
    fail("{}: line {} column {} ({}): {} '{}'", file, line, col + 1, names[col], what, text);
  }
};

double parse_double(std::string_view s, std::size_t col, const Cursor& at) {
  double v = 0;
  const char* first = s.data();
  if (!s.empty() && s.front() == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) {
    at.bad(col, s, "cannot parse as a number:");
  }
  if (!std::isfinite(v)) at.bad(col, s, "value is not finite:");
  return v;
}

float parse_float(std::string_view s, std::size_t col, const Cursor& at) {
  float v = 0;
  const char* first = s.data();
  if (!s.empty() && s.front() == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) {
    at.bad(col, s, "cannot parse as a float32 number:");
  }
  if (!std::isfinite(v)) at.bad(col, s, "value is not finite:");
  return v;
}

int64_t parse_int(std::string_view s, std::size_t col, const Cursor& at) {
  int64_t v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) {
    at.bad(col, s, "cannot parse as an integer:");
  }
  return v;
}

uint8_t parse_flag(std::string_view s, std::size_t col, const Cursor& at) {
  if (s == "0" || s == "false" || s == "False") return 0;
  if (s == "1" || s == "true" || s == "True") return 1;
  at.bad(col, s, "expected 0 or 1, got");
}

// Column index of name, or -1.
int find_column(const std::map<std::string, int>& cols, const std::string& name) {
  auto it = cols.find(name);
  return it == cols.end() ? -1 : it->second;
}

// Indices of prefix0, prefix1, ... (contiguous from 0).
std::vector<int> numbered_columns(const std::map<std::string, int>& cols,
                                  const std::string& prefix) {
  std::vector<int> out;
  for (int i = 0;; ++i) {
    const int c = find_column(cols, prefix + std::to_string(i));
    if (c < 0) break;
    out.push_back(c);
  }
  return out;
}

}  // namespace

Dataset read_csv(const std::filesystem::path& path) {
  const std::string src = path.string();
  std::error_code ec;
  require(std::filesystem::is_regular_file(path, ec), "{}: no such file", src);
  const std::string text = read_text_file(path);

  Dataset ds;
  std::optional<ActionKind> kind;
  int64_t num_actions = 0;

  std::size_t pos = 0;
  int64_t line_no = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    line = std::string_view(text).substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    return true;
  };

  // Comments (key=value) up to the header.
  std::string_view line;
  bool have_header = false;
  while (next_line(line)) {
    line = trim_csv_field(line);
    if (line.empty()) continue;
    if (line.front() != '#') {
      have_header = true;
      break;
    }
    std::string_view body = trim_csv_field(line.substr(1));
    const std::size_t eq = body.find('=');
    if (eq == std::string_view::npos) continue;
    const std::string key(trim_csv_field(body.substr(0, eq)));
    const std::string value(trim_csv_field(body.substr(eq + 1)));
    try {
      if (key == "env_id") ds.env_id = value;
      if (key == "action_kind") kind = parse_action_kind(value);
      if (key == "num_actions") {
        std::size_t used = 0;
        num_actions = std::stoll(value, &used);
        require(used == value.size(), "{}: line {}: bad num_actions '{}'", src, line_no, value);
        checked_num_actions(num_actions, fmt::format("{}: line {}", src, line_no), "num_actions");
      }
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      fail("{}: line {}: bad {} '{}': {}", src, line_no, key, value, e.what());
    }
  }
  require(have_header, "{}: empty file (no header line)", src);

  std::vector<std::string> names;
  std::map<std::string, int> cols;
  for (std::string_view f : split_csv_fields(line)) {
    const std::string name(f);
    require(cols.emplace(name, static_cast<int>(names.size())).second,
            "{}: line {}: duplicate column '{}'", src, line_no, name);
    names.push_back(name);
  }
  const int64_t header_line = line_no;
  auto need = [&](const std::string& name) {
    const int c = find_column(cols, name);
    require(c >= 0, "{}: line {}: header has no column '{}'", src, header_line, name);
    return c;
  };
  const int c_episode = need("episode"), c_t = need("t"), c_reward = need("reward");
  const int c_term = need("terminated"), c_trunc = need("truncated");
  const std::vector<int> c_obs = numbered_columns(cols, "obs_");
  const std::vector<int> c_next = numbered_columns(cols, "next_obs_");
  require(!c_obs.empty(), "{}: line {}: header has no obs_0 column", src, header_line);
  // Numbered columns run 0, 1, 2, ... without a gap: obs_0, obs_2 would otherwise read as one
  // column and drop obs_2 silently.
  for (const auto& [name, c] : cols) {
    for (const auto& [prefix, found] :
         {std::pair<std::string, const std::vector<int>*>{"obs_", &c_obs},
          std::pair<std::string, const std::vector<int>*>{"next_obs_", &c_next}}) {
      if (name.rfind(prefix, 0) != 0 || name.size() == prefix.size() ||
          name.find_first_not_of("0123456789", prefix.size()) != std::string::npos)
        continue;
      require(std::find(found->begin(), found->end(), c) != found->end(),
              "{}: line {}: column '{}' but no {}{} (numbered columns must run 0, 1, 2, ... "
              "without a gap)",
              src, header_line, name, prefix, found->size());
    }
  }
  // No next_obs_ column at all: an (s, a)-only dataset.
  const bool has_next = !c_next.empty();
  require(!has_next || c_next.size() == c_obs.size(),
          "{}: line {}: {} obs_ columns but {} next_obs_ columns", src, header_line, c_obs.size(),
          c_next.size());
  std::vector<int> c_act;
  if (find_column(cols, "action") >= 0) {
    c_act = {find_column(cols, "action")};
    if (!kind) kind = ActionKind::kDiscrete;
  } else {
    c_act = numbered_columns(cols, "action_");
    require(!c_act.empty(), "{}: line {}: header has neither 'action' nor 'action_0'", src,
            header_line);
    require(kind != ActionKind::kDiscrete, "{}: line {}: discrete datasets use one 'action' column",
            src, header_line);
    kind = ActionKind::kContinuous;
  }
  ds.action_kind = *kind;
  const int d = static_cast<int>(c_obs.size());
  const int k = static_cast<int>(c_act.size());

  std::vector<float> obs, next_obs, cont;
  std::vector<double> disc;
  std::vector<int64_t> row_lines, steps;
  std::set<int64_t> seen_episodes;
  int64_t cur_episode = 0, prev_t = 0;
  bool open_episode = false;
  while (next_line(line)) {
    if (trim_csv_field(line).empty()) continue;
    const std::vector<std::string_view> f = split_csv_fields(line);
    const Cursor at{src, line_no, names};
    require(f.size() == names.size(), "{}: line {}: {} fields, header has {}", src, line_no,
            f.size(), names.size());
    const int64_t episode = parse_int(f[c_episode], c_episode, at);
    const int64_t t = parse_int(f[c_t], c_t, at);
    if (!open_episode || episode != cur_episode) {
      if (open_episode) ds.episode_starts.push_back(static_cast<int64_t>(ds.rewards.size()));
      if (!seen_episodes.insert(episode).second) {
        at.bad(c_episode, f[c_episode],
               "episode seen before (rows of one episode must be contiguous):");
      }
      if (t < 0) at.bad(c_t, f[c_t], "t must be >= 0, got");
      cur_episode = episode;
      open_episode = true;
    } else if (t <= prev_t) {
      at.bad(c_t, f[c_t],
             fmt::format("t must increase within an episode (after {} in episode {}), got", prev_t,
                         episode));
    }
    // A flag on the previous row of this episode would have ended it.
    if (ds.episode_starts.back() < static_cast<int64_t>(ds.rewards.size()) &&
        (ds.terminated.back() || ds.truncated.back())) {
      fail("{}: line {}: episode {} continues after a row with terminated/truncated set (line {})",
           src, line_no, episode, row_lines.back());
    }
    prev_t = t;
    steps.push_back(t);
    for (int j = 0; j < d; ++j) obs.push_back(parse_float(f[c_obs[j]], c_obs[j], at));
    if (has_next)
      for (int j = 0; j < d; ++j) next_obs.push_back(parse_float(f[c_next[j]], c_next[j], at));
    if (ds.action_kind == ActionKind::kDiscrete) {
      const double a = parse_double(f[c_act[0]], c_act[0], at);
      if (a != std::floor(a) || a < 0 || a >= 2147483647.0 ||
          (num_actions > 0 && a >= static_cast<double>(num_actions))) {
        at.bad(c_act[0], f[c_act[0]],
               num_actions > 0
                   ? fmt::format("discrete action must be an integer in [0, {}), got", num_actions)
                   : std::string("discrete action must be a non-negative integer, got"));
      }
      disc.push_back(a);
    } else {
      for (int j = 0; j < k; ++j) cont.push_back(parse_float(f[c_act[j]], c_act[j], at));
    }
    ds.rewards.push_back(parse_double(f[c_reward], c_reward, at));
    ds.terminated.push_back(parse_flag(f[c_term], c_term, at));
    ds.truncated.push_back(parse_flag(f[c_trunc], c_trunc, at));
    row_lines.push_back(line_no);
  }
  require(!ds.rewards.empty(), "{}: no data rows after the header (empty dataset)", src);
  const int64_t n = static_cast<int64_t>(ds.rewards.size());
  ds.episode_starts.push_back(n);
  if (!ds.terminated.back() && !ds.truncated.back()) ds.truncated.back() = 1;
  // Episodes that stop without a flag (the next row starts another episode) are truncated.
  for (std::size_t e = 1; e + 1 < ds.episode_starts.size(); ++e) {
    const int64_t last = ds.episode_starts[e] - 1;
    if (!ds.terminated[last] && !ds.truncated[last]) ds.truncated[last] = 1;
  }
  ds.observations = Eigen::Map<RowMatrixF>(obs.data(), n, d);
  ds.next_observations =
      has_next ? RowMatrixF(Eigen::Map<RowMatrixF>(next_obs.data(), n, d)) : RowMatrixF(0, d);
  if (ds.action_kind == ActionKind::kDiscrete) {
    ds.actions = discrete_actions_from_floats(disc, static_cast<int>(num_actions), src, "action");
    ds.num_actions = resolve_num_actions(static_cast<int>(num_actions), ds.actions);
  } else {
    ds.continuous_actions = Eigen::Map<RowMatrixF>(cont.data(), n, k);
  }
  // t becomes the time index only where steps are missing. Files where t rises by 1 in every
  // episode (all that older versions accepted, which ignored an episode's first t) read as before.
  bool gaps = false;
  for (int e = 0; e < ds.num_episodes() && !gaps; ++e)
    for (int64_t i = ds.episode_begin(e) + 1; i < ds.episode_end(e) && !gaps; ++i)
      gaps = steps[i] != steps[i - 1] + 1;
  if (gaps) ds.time_index = std::move(steps);
  validate(ds, src);
  return ds;
}

std::string to_csv(const Dataset& ds) {
  fmt::memory_buffer out;
  auto put = [&]<typename... A>(fmt::format_string<A...> f, A&&... args) {
    fmt::format_to(std::back_inserter(out), f, std::forward<A>(args)...);
  };
  put("# batchirl dataset (CSV); one transition per line\n");
  if (!ds.env_id.empty()) put("# env_id={}\n", ds.env_id);
  put("# action_kind={}\n", action_kind_name(ds.action_kind));
  if (ds.action_kind == ActionKind::kDiscrete) put("# num_actions={}\n", ds.num_actions);
  const int d = ds.obs_dim();
  put("episode,t");
  for (int j = 0; j < d; ++j) put(",obs_{}", j);
  if (ds.action_kind == ActionKind::kDiscrete) {
    put(",action");
  } else {
    for (int j = 0; j < ds.act_dim(); ++j) put(",action_{}", j);
  }
  put(",reward,terminated,truncated");
  const bool next = ds.has_next_observations();
  if (next)
    for (int j = 0; j < d; ++j) put(",next_obs_{}", j);
  put("\n");
  const std::vector<int64_t> steps = ds.time_steps();
  for (int e = 0; e < ds.num_episodes(); ++e) {
    for (int64_t i = ds.episode_begin(e); i < ds.episode_end(e); ++i) {
      put("{},{}", e, steps[i]);
      for (int j = 0; j < d; ++j) put(",{}", ds.observations(i, j));
      if (ds.action_kind == ActionKind::kDiscrete) {
        put(",{}", ds.actions[i]);
      } else {
        for (int j = 0; j < ds.act_dim(); ++j) put(",{}", ds.continuous_actions(i, j));
      }
      put(",{},{},{}", ds.rewards[i], ds.terminated[i], ds.truncated[i]);
      if (next)
        for (int j = 0; j < d; ++j) put(",{}", ds.next_observations(i, j));
      put("\n");
    }
  }
  return fmt::to_string(out);
}

void write_csv(const std::filesystem::path& path, const Dataset& ds) {
  validate(ds, fmt::format("dataset to write to {}", path.string()));
  write_text_atomically(path, to_csv(ds));
}

}  // namespace batchirl
