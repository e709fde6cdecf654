#include "batchirl/data/d4rl_io.h"

#include <algorithm>
#include <cmath>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/h5_util.h"
#include "batchirl/data/validation.h"

namespace batchirl {

namespace {

bool all_nonnegative_integers(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) {
    return std::isfinite(x) && x >= 0 && x == std::floor(x) && x < 2147483648.0;
  });
}

// The metadata/ entries batchirl writes; all optional on read.
struct Metadata {
  std::string env_id;
  std::string action_kind;  // "" if absent
  int64_t num_actions = 0;
  int64_t max_episode_steps = 0;
};

Metadata read_metadata(const H5::H5File& file, const std::string& src) {
  Metadata m;
  if (h5::is_dataset(file, "metadata/env_id"))
    m.env_id = h5::read_string(file, "metadata/env_id", src);
  if (h5::is_dataset(file, "metadata/action_kind")) {
    m.action_kind = h5::read_string(file, "metadata/action_kind", src);
  }
  auto read_scalar = [&](const std::string& name) -> int64_t {
    h5::Array<int64_t> a = h5::read_numeric<int64_t>(file, name, src);
    require(a.values.size() == 1, "{}: '{}' must be a scalar", src, name);
    return a.values[0];
  };
  if (h5::is_dataset(file, "metadata/num_actions"))
    m.num_actions = read_scalar("metadata/num_actions");
  if (h5::is_dataset(file, "metadata/max_episode_steps")) {
    m.max_episode_steps = read_scalar("metadata/max_episode_steps");
  }
  return m;
}

RowMatrixF to_matrix(const h5::Array<float>& a, int64_t rows, int64_t cols) {
  RowMatrixF m(rows, cols);
  std::copy(a.values.begin(), a.values.end(), m.data());
  return m;
}

}  // namespace

namespace {

Dataset read_d4rl_file(const std::filesystem::path& path) {
  const std::string src = path.string();
  H5::H5File file = h5::open_for_reading(path);

  h5::Array<float> obs = h5::read_numeric<float>(file, "observations", src);
  require(obs.dims.size() == 2, "{}: observations must have shape (N, obs_dim), got rank {}", src,
          obs.dims.size());
  const int64_t n = static_cast<int64_t>(obs.dims[0]);
  const int64_t d = static_cast<int64_t>(obs.dims[1]);
  require(n > 0, "{}: observations is empty (0 rows)", src);
  require(d > 0, "{}: observations has 0 columns", src);

  h5::Array<double> act = h5::read_numeric<double>(file, "actions", src);
  require((act.dims.size() == 1 || act.dims.size() == 2) && static_cast<int64_t>(act.dims[0]) == n,
          "{}: actions must have shape ({},) or ({}, k), got rank {} with {} rows", src, n, n,
          act.dims.size(), act.rows());

  h5::Array<double> rew = h5::read_numeric<double>(file, "rewards", src);
  require((rew.dims.size() == 1 || (rew.dims.size() == 2 && rew.dims[1] == 1)) &&
              static_cast<int64_t>(rew.rows()) == n,
          "{}: rewards must have shape ({},) or ({}, 1), got rank {} with {} rows", src, n, n,
          rew.dims.size(), rew.rows());

  std::vector<uint8_t> terminals = h5::read_bools(file, "terminals", src);
  require(static_cast<int64_t>(terminals.size()) == n, "{}: terminals has {} rows, expected {}",
          src, terminals.size(), n);

  const Metadata meta = read_metadata(file, src);
  std::vector<uint8_t> timeouts(n, 0);
  if (h5::exists(file, "timeouts")) {
    timeouts = h5::read_bools(file, "timeouts", src);
    require(static_cast<int64_t>(timeouts.size()) == n, "{}: timeouts has {} rows, expected {}",
            src, timeouts.size(), n);
  } else if (meta.max_episode_steps > 0) {
    // D4RL's fallback for files without timeouts: the (max_episode_steps-1)-th step of an
    // episode is a timeout.
    int64_t step = 0;
    for (int64_t i = 0; i < n; ++i) {
      if (!terminals[i] && step == meta.max_episode_steps - 1) timeouts[i] = 1;
      step = (terminals[i] || timeouts[i]) ? 0 : step + 1;
    }
  }

  const bool has_next = h5::exists(file, "next_observations");
  h5::Array<float> next_obs;
  if (has_next) {
    next_obs = h5::read_numeric<float>(file, "next_observations", src);
    require(next_obs.dims == obs.dims,
            "{}: next_observations must have shape ({}, {}) like observations", src, n, d);
  }

  // batchirl's optional per-transition time step (Dataset::time_index): the original t of each
  // row where steps are missing (subsampled demonstrations). Gaps leave s' = observations[i+1]
  // wrong, so timesteps without next_observations is an (s, a)-only dataset: every row kept, no
  // s' (batchirl writes one so).
  std::vector<int64_t> timesteps;
  const bool sa_only = !has_next && h5::exists(file, "timesteps");
  if (h5::exists(file, "timesteps")) {
    const h5::Array<double> ts = h5::read_numeric<double>(file, "timesteps", src);
    require(ts.dims.size() == 1 && static_cast<int64_t>(ts.dims[0]) == n,
            "{}: timesteps must have shape ({},), got rank {} with {} rows", src, n, ts.dims.size(),
            ts.rows());
    timesteps.resize(n);
    for (int64_t i = 0; i < n; ++i) {
      const double v = ts.values[i];
      if (!std::isfinite(v) || v != std::floor(v) || v < 0 || v >= 9007199254740992.0)
        fail("{}: timesteps row {}: {} is not a non-negative integer", src, i, v);
      timesteps[i] = static_cast<int64_t>(v);
    }
  }

  Dataset ds;
  ds.env_id = meta.env_id;
  if (!meta.action_kind.empty()) {
    try {
      ds.action_kind = parse_action_kind(meta.action_kind);
    } catch (const Error& e) {
      fail("{}: metadata/action_kind: {}", src, e.what());
    }
  } else {
    ds.action_kind = (act.dims.size() == 1 && all_nonnegative_integers(act.values))
                         ? ActionKind::kDiscrete
                         : ActionKind::kContinuous;
  }

  // All rows first (validated as one block), then the per-episode bookkeeping.
  std::vector<int32_t> actions;
  RowMatrixF cont;
  if (ds.action_kind == ActionKind::kDiscrete) {
    require(act.row_width() == 1, "{}: discrete actions must have shape ({},) or ({}, 1)", src, n,
            n);
    const int num_actions = checked_num_actions(meta.num_actions, src, "metadata/num_actions");
    actions = discrete_actions_from_floats(act.values, num_actions, src, "actions");
    ds.num_actions = resolve_num_actions(num_actions, actions);
  } else {
    const int64_t k = static_cast<int64_t>(act.row_width());
    cont.resize(n, k);
    for (int64_t i = 0; i < n * k; ++i) cont.data()[i] = static_cast<float>(act.values[i]);
  }
  const RowMatrixF observations = to_matrix(obs, n, d);
  const RowMatrixF next_observations = has_next ? to_matrix(next_obs, n, d) : RowMatrixF();

  // Which rows to keep, their s', and the episode ends.
  std::vector<int64_t> keep;
  keep.reserve(n);
  std::vector<int64_t> next_row(n, -1);  // -1: s' = s (terminal without next_observations)
  std::vector<uint8_t> term_out, trunc_out;
  std::vector<int64_t> starts{0};
  int64_t b = 0;
  while (b < n) {
    int64_t e = b;
    while (e < n && !terminals[e] && !timeouts[e]) ++e;
    const bool cut_at_file_end = (e == n);
    if (cut_at_file_end) e = n - 1;  // last row of the file ends the fragment
    // Episode rows [b, e].
    int64_t last = e;
    if (!has_next && !sa_only && !terminals[e])
      --last;  // s' of a timeout/file-end row was never recorded
    if (last >= b) {
      for (int64_t i = b; i <= last; ++i) {
        keep.push_back(i);
        if (has_next) {
          next_row[i] = i;
        } else {
          next_row[i] = (i < e || !terminals[i]) ? i + 1 : -1;
        }
        term_out.push_back(0);
        trunc_out.push_back(0);
      }
      term_out.back() = terminals[last];
      trunc_out.back() = (last == e) ? (timeouts[e] || (cut_at_file_end && !terminals[e])) : 1;
      starts.push_back(static_cast<int64_t>(keep.size()));
    }
    b = e + 1;
  }
  const int64_t m = static_cast<int64_t>(keep.size());
  require(m > 0,
          "{}: no usable transitions (every episode has a single timeout row and the file "
          "has no next_observations)",
          src);

  ds.observations.resize(m, d);
  ds.next_observations.resize(sa_only ? 0 : m, d);
  if (ds.action_kind == ActionKind::kContinuous) ds.continuous_actions.resize(m, cont.cols());
  ds.rewards.resize(m);
  if (ds.action_kind == ActionKind::kDiscrete) ds.actions.resize(m);
  for (int64_t j = 0; j < m; ++j) {
    const int64_t i = keep[j];
    ds.observations.row(j) = observations.row(i);
    if (has_next) {
      ds.next_observations.row(j) = next_observations.row(i);
    } else if (!sa_only) {
      ds.next_observations.row(j) = observations.row(next_row[i] < 0 ? i : next_row[i]);
    }
    if (ds.action_kind == ActionKind::kDiscrete) {
      ds.actions[j] = actions[i];
    } else {
      ds.continuous_actions.row(j) = cont.row(i);
    }
    ds.rewards[j] = rew.values[i];
  }
  ds.terminated = std::move(term_out);
  ds.truncated = std::move(trunc_out);
  ds.episode_starts = std::move(starts);
  if (!timesteps.empty()) {  // has_next or sa_only: every row is kept
    for (int e = 0; e < ds.num_episodes(); ++e)
      for (int64_t i = ds.episode_begin(e) + 1; i < ds.episode_end(e); ++i)
        if (timesteps[i] <= timesteps[i - 1])
          fail(
              "{}: timesteps row {}: t = {} does not follow t = {} (must increase within an "
              "episode)",
              src, i, timesteps[i], timesteps[i - 1]);
    ds.time_index = std::move(timesteps);
    if (ds.time_steps_are_consecutive()) ds.time_index.clear();
  }
  validate(ds, src);
  return ds;
}

}  // namespace

Dataset read_d4rl(const std::filesystem::path& path) {
  // The backstop for a corrupt HDF5 structure that no helper named (h5::guard).
  return h5::guard(path.string(), [&] { return read_d4rl_file(path); });
}

void write_d4rl(const std::filesystem::path& path, const Dataset& ds) {
  validate(ds, fmt::format("dataset to write to {}", path.string()));
  h5::quiet();
  const hsize_t n = static_cast<hsize_t>(ds.num_transitions());
  const hsize_t d = static_cast<hsize_t>(ds.obs_dim());
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    try {
      H5::H5File file = h5::create_file(tmp);
      const h5::WriteOptions gz{.gzip = true};
      h5::write_floats(file, "observations", ds.observations.data(), {n, d}, gz);
      const bool next = ds.has_next_observations();
      if (next)
        h5::write_floats(file, "next_observations", ds.next_observations.data(), {n, d}, gz);
      if (ds.action_kind == ActionKind::kDiscrete) {
        // D4RL stores even discrete actions as float32 (exact below 2^24).
        std::vector<float> a(ds.actions.begin(), ds.actions.end());
        h5::write_floats(file, "actions", a.data(), {n}, gz);
      } else {
        h5::write_floats(file, "actions", ds.continuous_actions.data(),
                         {n, static_cast<hsize_t>(ds.act_dim())}, gz);
      }
      const bool rewards_are_f32 = std::all_of(ds.rewards.begin(), ds.rewards.end(), [](double r) {
        return static_cast<double>(static_cast<float>(r)) == r;
      });
      if (rewards_are_f32) {
        std::vector<float> r(ds.rewards.begin(), ds.rewards.end());
        h5::write_floats(file, "rewards", r.data(), {n}, gz);
      } else {
        h5::write_doubles(file, "rewards", ds.rewards.data(), {n}, gz);
      }
      h5::write_bools(file, "terminals", ds.terminated, gz);
      h5::write_bools(file, "timeouts", ds.truncated, gz);
      // Only where steps are missing, or where there is no s' (timesteps without
      // next_observations reads back as (s, a)-only): whole recordings stay byte-identical to
      // older versions.
      if (!next || !ds.time_steps_are_consecutive()) {
        const std::vector<int64_t> steps = ds.time_steps();
        h5::write_int64s(file, "timesteps", steps.data(), {n}, gz);
      }
      H5::Group meta = h5::create_group(file, "metadata");
      h5::write_string(meta, "env_id", ds.env_id);
      h5::write_string(meta, "action_kind", action_kind_name(ds.action_kind));
      h5::write_int32_scalar(meta, "num_actions", ds.num_actions);
      h5::write_string(meta, "writer", "batchirl");
    } catch (const H5::Exception& e) {
      fail("{}: HDF5 write failed: {}", path.string(), e.getDetailMsg());
    }
  });
}

}  // namespace batchirl
