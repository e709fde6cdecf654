#include "batchirl/data/minari_io.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <regex>
#include <span>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/limits.h"
#include "batchirl/data/h5_util.h"
#include "batchirl/data/validation.h"

namespace batchirl {

namespace fs = std::filesystem;

nlohmann::json parse_json_allowing_infinity(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 16);
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      out += c;
      continue;
    }
    bool replaced = false;
    for (std::string_view token : {"-Infinity", "Infinity", "NaN"}) {
      if (text.substr(i, token.size()) == token) {
        out += '"';
        out += token;
        out += '"';
        i += token.size() - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) out += c;
  }
  return nlohmann::json::parse(out);  // throws nlohmann::json::parse_error on bad JSON
}

double json_number(const nlohmann::json& v) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const std::string& s = v.get_ref<const std::string&>();
    if (s == "Infinity") return std::numeric_limits<double>::infinity();
    if (s == "-Infinity") return -std::numeric_limits<double>::infinity();
    if (s == "NaN") return std::numeric_limits<double>::quiet_NaN();
  }
  fail("expected a number, got {}", v.dump());
}

fs::path minari_data_dir(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return path.parent_path();
  if (fs::is_directory(path, ec)) {
    if (fs::is_regular_file(path / "main_data.hdf5", ec)) return path;
    if (fs::is_regular_file(path / "data" / "main_data.hdf5", ec)) return path / "data";
    fail("{}: not a Minari dataset (no main_data.hdf5 or data/main_data.hdf5)", path.string());
  }
  fail("{}: no such file or directory", path.string());
}

namespace {

// What metadata.json says (all optional).
struct MinariMeta {
  bool present = false;
  int64_t total_episodes = -1, total_steps = -1;
  std::string env_id;
  bool has_action_space = false;
  ActionKind action_kind = ActionKind::kDiscrete;
  int64_t num_actions = 0, action_start = 0;
  std::optional<ActionSpace> box;  // a Box action_space with its bounds
};

MinariMeta read_meta(const fs::path& file) {
  MinariMeta m;
  std::error_code ec;
  if (!fs::exists(file, ec)) return m;
  m.present = true;
  const std::string src = file.string();
  nlohmann::json j;
  try {
    j = parse_json_allowing_infinity(read_text_file(file));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: invalid JSON: {}", src, e.what());
  }
  require(j.is_object(), "{}: expected a JSON object", src);
  try {
    if (j.contains("data_format")) {
      const std::string f = j.at("data_format").get<std::string>();
      require(f == "hdf5", "{}: data_format is '{}'; only \"hdf5\" is supported", src, f);
    }
    // Counts must be JSON integers within their caps (a float such as 1e30 would convert to
    // garbage).
    auto count = [&](const nlohmann::json& v, const char* key, int64_t cap) {
      require(v.is_number_integer(), "{}: {}: must be an integer, got {}", src, key, v.dump());
      require(!v.is_number_unsigned() || v.get<uint64_t>() <= static_cast<uint64_t>(cap),
              "{}: {}: {} is over the cap of {}", src, key, v.dump(), cap);
      const int64_t n = v.get<int64_t>();
      require(n >= 0, "{}: {}: must be >= 0, got {}", src, key, n);
      require(n <= cap, "{}: {}: {} is over the cap of {}", src, key, n, cap);
      return n;
    };
    if (j.contains("total_episodes"))
      m.total_episodes = count(j.at("total_episodes"), "total_episodes", limits::kMaxTransitions);
    if (j.contains("total_steps"))
      m.total_steps = count(j.at("total_steps"), "total_steps", limits::kMaxTransitions);
    // Spaces and env_spec are JSON documents stored as strings.
    auto sub = [&](const char* key) {
      const nlohmann::json& v = j.at(key);
      return v.is_string() ? parse_json_allowing_infinity(v.get<std::string>()) : v;
    };
    if (j.contains("env_spec") && !j.at("env_spec").is_null()) {
      const nlohmann::json spec = sub("env_spec");
      if (spec.is_object() && spec.contains("id") && spec.at("id").is_string()) {
        m.env_id = spec.at("id").get<std::string>();
      }
    }
    if (j.contains("observation_space") && !j.at("observation_space").is_null()) {
      const std::string type = sub("observation_space").at("type").get<std::string>();
      require(type == "Box" || type == "Discrete",
              "{}: observation_space type '{}' is not supported (Box or Discrete only)", src, type);
    }
    if (j.contains("action_space") && !j.at("action_space").is_null()) {
      const nlohmann::json space = sub("action_space");
      const std::string type = space.at("type").get<std::string>();
      m.has_action_space = true;
      if (type == "Discrete") {
        m.action_kind = ActionKind::kDiscrete;
        require(space.at("n").is_number_integer(), "{}: action_space.n: must be an integer, got {}",
                src, space.at("n").dump());
        m.num_actions = count(space.at("n"), "action_space.n", limits::kMaxActions);
        require(m.num_actions > 0, "{}: action_space: n = {} must be > 0", src, m.num_actions);
        if (space.contains("start")) {
          require(space.at("start").is_number_integer(),
                  "{}: action_space.start: must be an integer, got {}", src,
                  space.at("start").dump());
          m.action_start = space.at("start").get<int64_t>();
        }
      } else if (type == "Box") {
        m.action_kind = ActionKind::kContinuous;
        if (space.contains("low") || space.contains("high")) {
          try {
            m.box = ActionSpace::from_json(space);
          } catch (const Error& e) {
            fail("{}: action_space: {}", src, e.what());
          }
        }
      } else {
        fail("{}: action_space type '{}' is not supported (Discrete or Box only)", src, type);
      }
    }
  } catch (const nlohmann::json::exception& e) {
    fail("{}: unexpected metadata: {}", src, e.what());
  }
  return m;
}

struct RawEpisode {
  int64_t id = 0;
  std::string name;
  int64_t steps = 0;
  int64_t obs_dim = 0, act_width = 0;
  std::vector<float> obs;       // (T+1) x d
  std::vector<double> actions;  // T x act_width
  bool integer_actions = false;
  std::vector<double> rewards;  // T
  std::vector<uint8_t> term, trunc;
};

RawEpisode read_episode(const H5::H5File& file, const std::string& name, int64_t id,
                        const std::string& src) {
  RawEpisode ep;
  ep.id = id;
  ep.name = name;
  H5::Group g = file.openGroup(name);
  auto field = [&](const char* f) { return name + "/" + f; };
  for (const char* f : {"observations", "actions"}) {
    require(!h5::is_group(file, field(f)),
            "{}: {} is a group (Dict/Tuple spaces are not supported)", src, field(f));
  }
  h5::Array<float> obs = h5::read_numeric<float>(file, field("observations"), src);
  require(obs.dims.size() == 1 || obs.dims.size() == 2,
          "{}: {} must have shape (T+1,) or (T+1, d), got rank {}", src, field("observations"),
          obs.dims.size());
  require(obs.rows() >= 2, "{}: {} has {} rows; an episode needs >= 1 step (T+1 >= 2 rows)", src,
          field("observations"), obs.rows());
  ep.steps = static_cast<int64_t>(obs.rows()) - 1;
  ep.obs_dim = static_cast<int64_t>(obs.row_width());
  ep.obs = std::move(obs.values);
  const int64_t t = ep.steps;

  h5::Array<double> act = h5::read_numeric<double>(file, field("actions"), src);
  require((act.dims.size() == 1 || act.dims.size() == 2) && static_cast<int64_t>(act.rows()) == t,
          "{}: {} must have {} rows (observations has T+1 = {}), got rank {} with {} rows", src,
          field("actions"), t, t + 1, act.dims.size(), act.rows());
  ep.act_width = static_cast<int64_t>(act.row_width());
  ep.integer_actions = file.openDataSet(field("actions")).getTypeClass() == H5T_INTEGER;
  ep.actions = std::move(act.values);

  h5::Array<double> rew = h5::read_numeric<double>(file, field("rewards"), src);
  require((rew.dims.size() == 1 || (rew.dims.size() == 2 && rew.dims[1] == 1)) &&
              static_cast<int64_t>(rew.rows()) == t,
          "{}: {} must have shape ({},), got rank {} with {} rows", src, field("rewards"), t,
          rew.dims.size(), rew.rows());
  ep.rewards = std::move(rew.values);

  ep.term = h5::read_bools(file, field("terminations"), src);
  ep.trunc = h5::read_bools(file, field("truncations"), src);
  require(static_cast<int64_t>(ep.term.size()) == t, "{}: {} has {} rows, expected {}", src,
          field("terminations"), ep.term.size(), t);
  require(static_cast<int64_t>(ep.trunc.size()) == t, "{}: {} has {} rows, expected {}", src,
          field("truncations"), ep.trunc.size(), t);
  for (int64_t i = 0; i + 1 < t; ++i) {
    if (ep.term[i] || ep.trunc[i]) {
      fail("{}: {} row {}: set before the episode's last step ({})", src,
           field(ep.term[i] ? "terminations" : "truncations"), i, t - 1);
    }
  }
  if (g.attrExists("total_steps")) {
    const int64_t attr = h5::read_int_attr(g, "total_steps", src);
    require(attr == t, "{}: {} attribute total_steps = {} but the episode has {} steps", src, name,
            attr, t);
  }
  return ep;
}

}  // namespace

namespace {

Dataset read_minari_file(const fs::path& path) {
  const fs::path dir = minari_data_dir(path);
  const fs::path main = fs::is_regular_file(path) ? path : dir / "main_data.hdf5";
  const MinariMeta meta = read_meta(dir / "metadata.json");
  const std::string src = main.string();
  H5::H5File file = h5::open_for_reading(main);

  // Root groups episode_{id}; other entries are ignored.
  std::vector<std::pair<int64_t, std::string>> names;
  try {
    const hsize_t count = file.getNumObjs();
    static const std::regex kEpisode("episode_([0-9]+)");
    for (hsize_t i = 0; i < count; ++i) {
      const std::string name = file.getObjnameByIdx(i);
      std::smatch m;
      if (std::regex_match(name, m, kEpisode) && h5::is_group(file, name)) {
        names.emplace_back(std::stoll(m[1].str()), name);
      }
    }
  } catch (const H5::Exception& e) {
    fail("{}: cannot list episodes: {}", src, e.getDetailMsg());
  } catch (const std::out_of_range&) {
    fail("{}: episode id too large", src);
  }
  require(!names.empty(), "{}: no episode_{{id}} groups (empty dataset)", src);
  std::sort(names.begin(), names.end());

  std::vector<RawEpisode> eps;
  eps.reserve(names.size());
  int64_t total = 0;
  for (const auto& [id, name] : names) {
    eps.push_back(read_episode(file, name, id, src));
    const RawEpisode& ep = eps.back();
    const RawEpisode& first = eps.front();
    require(ep.obs_dim == first.obs_dim, "{}: {}/observations has {} columns, {} has {}", src, name,
            ep.obs_dim, first.name, first.obs_dim);
    require(ep.act_width == first.act_width, "{}: {}/actions has width {}, {} has {}", src, name,
            ep.act_width, first.name, first.act_width);
    total += ep.steps;
  }
  if (meta.total_episodes >= 0) {
    require(meta.total_episodes == static_cast<int64_t>(eps.size()),
            "{}: total_episodes = {} but {} has {} episodes", (dir / "metadata.json").string(),
            meta.total_episodes, src, eps.size());
  }
  if (meta.total_steps >= 0) {
    require(meta.total_steps == total, "{}: total_steps = {} but {} has {} steps",
            (dir / "metadata.json").string(), meta.total_steps, src, total);
  }

  Dataset ds;
  ds.env_id = meta.env_id;
  ds.action_kind = meta.has_action_space         ? meta.action_kind
                   : eps.front().integer_actions ? ActionKind::kDiscrete
                                                 : ActionKind::kContinuous;
  const int64_t d = eps.front().obs_dim;
  const int64_t k = eps.front().act_width;
  if (ds.action_kind == ActionKind::kDiscrete) {
    require(k == 1, "{}: discrete actions must have shape (T,), got width {}", src, k);
  } else if (meta.box) {
    require(meta.box->dim() == k, "{}: action_space is {} but {}/actions has width {}",
            (dir / "metadata.json").string(), meta.box->describe(), eps.front().name, k);
    ds.action_low = meta.box->low();
    ds.action_high = meta.box->high();
  }
  ds.observations.resize(total, d);
  ds.next_observations.resize(total, d);
  if (ds.action_kind == ActionKind::kDiscrete) {
    ds.actions.reserve(total);
  } else {
    ds.continuous_actions.resize(total, k);
  }
  ds.rewards.reserve(total);
  ds.terminated.reserve(total);
  ds.truncated.reserve(total);
  int64_t row = 0;
  for (const RawEpisode& ep : eps) {
    const int64_t t = ep.steps;
    const Eigen::Map<const RowMatrixF> obs(ep.obs.data(), t + 1, d);
    ds.observations.middleRows(row, t) = obs.topRows(t);
    ds.next_observations.middleRows(row, t) = obs.bottomRows(t);
    if (ds.action_kind == ActionKind::kDiscrete) {
      std::vector<double> shifted(ep.actions);
      for (double& a : shifted) a -= static_cast<double>(meta.action_start);
      const std::vector<int32_t> a = discrete_actions_from_floats(
          shifted, static_cast<int>(meta.num_actions), src, ep.name + "/actions");
      ds.actions.insert(ds.actions.end(), a.begin(), a.end());
    } else {
      for (int64_t i = 0; i < t * k; ++i) {
        ds.continuous_actions.data()[row * k + i] = static_cast<float>(ep.actions[i]);
      }
    }
    ds.rewards.insert(ds.rewards.end(), ep.rewards.begin(), ep.rewards.end());
    ds.terminated.insert(ds.terminated.end(), ep.term.begin(), ep.term.end());
    ds.truncated.insert(ds.truncated.end(), ep.trunc.begin(), ep.trunc.end());
    // An episode that simply stops is a truncation (dataset.h).
    if (!ds.terminated.back() && !ds.truncated.back()) ds.truncated.back() = 1;
    row += t;
    ds.episode_starts.push_back(row);
  }
  if (ds.action_kind == ActionKind::kDiscrete) {
    ds.num_actions = resolve_num_actions(static_cast<int>(meta.num_actions), ds.actions);
  }
  validate(ds, src);
  return ds;
}

}  // namespace

Dataset read_minari(const fs::path& path) {
  // The backstop for a corrupt HDF5 structure that no helper named (h5::guard).
  return h5::guard(path.string(), [&] { return read_minari_file(path); });
}

namespace {

// A float32 bound as json.dumps writes the float64 that numpy's tolist() gives: shortest
// round-trip digits, "1.0" rather than "1", and the bare tokens Infinity / -Infinity.
std::string python_float(float v) {
  if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
  std::string s = fmt::format("{}", static_cast<double>(v));
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string json_float_list(std::span<const float> values) {
  std::string s = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    s += fmt::format("{}{}", i ? ", " : "", python_float(values[i]));
  }
  return s + "]";
}

// Box spaces as json.dumps writes them.
std::string box_space(std::span<const float> low, std::span<const float> high) {
  return fmt::format(
      R"({{"type": "Box", "dtype": "float32", "shape": [{}], "low": {}, "high": {}}})", low.size(),
      json_float_list(low), json_float_list(high));
}

// Unknown bounds: ±Infinity.
std::string box_space(int dim) {
  const float inf = std::numeric_limits<float>::infinity();
  return box_space(std::vector<float>(dim, -inf), std::vector<float>(dim, inf));
}

std::string dataset_id_for(const fs::path& dir) {
  std::string name = dir.filename().string();
  if (name.empty()) name = dir.parent_path().filename().string();
  static const std::regex kVersioned(".*-v[0-9]+");
  return std::regex_match(name, kVersioned) ? name : name + "-v0";
}

void write_main_file(const fs::path& file_path, const Dataset& ds) {
  H5::FileCreatPropList fcpl;
  // Keep episode_{i} in creation order, as Minari's writer does (track_order=True).
  H5Pset_link_creation_order(fcpl.getId(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  H5::H5File file = h5::create_file(file_path, fcpl);
  const h5::WriteOptions opt{.resizable = true};
  const hsize_t d = static_cast<hsize_t>(ds.obs_dim());
  for (int e = 0; e < ds.num_episodes(); ++e) {
    const int64_t b = ds.episode_begin(e), t = ds.episode_length(e);
    const hsize_t ht = static_cast<hsize_t>(t);
    H5::Group g = h5::create_group(file, fmt::format("episode_{}", e));
    h5::write_int64_attr(g, "id", e);
    h5::write_int64_attr(g, "total_steps", t);
    RowMatrixF obs(t + 1, d);
    obs.topRows(t) = ds.observations.middleRows(b, t);
    obs.row(t) = ds.next_observations.row(b + t - 1);
    h5::write_floats(g, "observations", obs.data(), {ht + 1, d}, opt);
    if (ds.action_kind == ActionKind::kDiscrete) {
      std::vector<int64_t> a(ds.actions.begin() + b, ds.actions.begin() + b + t);
      h5::write_int64s(g, "actions", a.data(), {ht}, opt);
    } else {
      h5::write_floats(g, "actions", ds.continuous_actions.row(b).data(),
                       {ht, static_cast<hsize_t>(ds.act_dim())}, opt);
    }
    h5::write_doubles(g, "rewards", ds.rewards.data() + b, {ht}, opt);
    h5::write_bools(g, "terminations",
                    std::vector<uint8_t>(ds.terminated.begin() + b, ds.terminated.begin() + b + t),
                    opt);
    h5::write_bools(g, "truncations",
                    std::vector<uint8_t>(ds.truncated.begin() + b, ds.truncated.begin() + b + t),
                    opt);
  }
}

std::string metadata_json(const fs::path& dir, const Dataset& ds) {
  nlohmann::ordered_json j;
  j["dataset_id"] = dataset_id_for(dir);
  j["total_episodes"] = ds.num_episodes();
  j["total_steps"] = ds.num_transitions();
  j["data_format"] = "hdf5";
  j["observation_space"] = box_space(ds.obs_dim());
  const ActionSpace actions = ds.action_space();
  j["action_space"] =
      ds.action_kind == ActionKind::kDiscrete
          ? fmt::format(R"({{"type": "Discrete", "dtype": "int64", "start": 0, "n": {}}})",
                        ds.num_actions)
          : box_space(actions.low(), actions.high());
  if (!ds.env_id.empty()) {
    // Gymnasium's EnvSpec.to_json fields; batchirl knows only the id.
    nlohmann::ordered_json spec;
    spec["id"] = ds.env_id;
    spec["entry_point"] = nullptr;
    spec["reward_threshold"] = nullptr;
    spec["nondeterministic"] = false;
    spec["max_episode_steps"] = nullptr;
    spec["order_enforce"] = true;
    spec["disable_env_checker"] = false;
    spec["kwargs"] = nlohmann::json::object();
    spec["additional_wrappers"] = nlohmann::json::array();
    spec["vector_entry_point"] = nullptr;
    j["env_spec"] = spec.dump();
  }
  j["author"] = "batchirl";
  return j.dump(1) + "\n";
}

}  // namespace

void write_minari(const fs::path& dir_in, const Dataset& ds) {
  const fs::path dir = dir_in.has_filename() ? dir_in : dir_in.parent_path();
  const std::string target = dir.string();
  validate(ds, fmt::format("dataset to write to {}", target));
  require(ds.has_next_observations(),
          "{}: the dataset has no next observations ((s, a)-only); Minari stores each episode's "
          "final observation (write D4RL or CSV instead)",
          target);
  require(ds.time_steps_are_consecutive(),
          "{}: the dataset's time index skips steps (subsampled episodes); Minari stores whole "
          "episodes and has no per-step time index (write D4RL or CSV instead)",
          target);
  for (int e = 0; e < ds.num_episodes(); ++e) {
    for (int64_t i = ds.episode_begin(e); i + 1 < ds.episode_end(e); ++i) {
      if (ds.next_observations.row(i) != ds.observations.row(i + 1)) {
        fail(
            "{}: episode {} row {}: next_observations differs from the next row's observations; "
            "Minari stores one observation sequence per episode (write D4RL or CSV instead)",
            target, e, i - ds.episode_begin(e));
      }
    }
  }
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    require(fs::is_directory(dir, ec) &&
                (fs::is_empty(dir, ec) || fs::exists(dir / "data" / "main_data.hdf5", ec)),
            "{}: exists and is not a Minari dataset directory; refusing to replace it", target);
  }
  h5::quiet();
  const fs::path tmp = fs::path(target + fmt::format(".tmp.{}", static_cast<long>(::getpid())));
  const fs::path old = fs::path(target + fmt::format(".old.{}", static_cast<long>(::getpid())));
  fs::remove_all(tmp, ec);
  try {
    fs::create_directories(tmp / "data");
    try {
      write_main_file(tmp / "data" / "main_data.hdf5", ds);
    } catch (const H5::Exception& e) {
      fail("{}: HDF5 write failed: {}", target, e.getDetailMsg());
    }
    write_text_atomically(tmp / "data" / "metadata.json", metadata_json(dir, ds));
    // rename() cannot replace a non-empty directory: move the old one aside first.
    const bool had_old = fs::exists(dir, ec);
    if (had_old) fs::rename(dir, old);
    try {
      fs::rename(tmp, dir);
    } catch (...) {
      if (had_old) fs::rename(old, dir, ec);
      throw;
    }
    if (had_old) fs::remove_all(old, ec);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(tmp, ec);
    fail("{}: cannot write: {}", target, e.what());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace batchirl
