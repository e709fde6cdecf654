#include "batchirl/data/dataset.h"

#include <algorithm>
#include <limits>
#include <numeric>

#include "batchirl/core/error.h"

namespace batchirl {

const char* action_kind_name(ActionKind kind) {
  return kind == ActionKind::kDiscrete ? "discrete" : "continuous";
}

ActionKind parse_action_kind(const std::string& name) {
  if (name == "discrete") return ActionKind::kDiscrete;
  if (name == "continuous") return ActionKind::kContinuous;
  fail("unknown action kind '{}' (expected 'discrete' or 'continuous')", name);
}

int Dataset::act_dim() const {
  return action_kind == ActionKind::kDiscrete ? 1 : static_cast<int>(continuous_actions.cols());
}

ActionSpace Dataset::action_space() const {
  if (action_kind == ActionKind::kDiscrete) return ActionSpace::discrete(num_actions);
  if (!action_low.empty() || !action_high.empty()) return ActionSpace::box(action_low, action_high);
  const float inf = std::numeric_limits<float>::infinity();
  return ActionSpace::box(act_dim(), -inf, inf);
}

void Dataset::set_action_space(const ActionSpace& space) {
  action_kind = space.kind();
  num_actions = space.n();
  action_low = space.low();
  action_high = space.high();
}

std::vector<int64_t> Dataset::episode_lengths() const {
  std::vector<int64_t> lengths(num_episodes());
  for (int e = 0; e < num_episodes(); ++e) lengths[e] = episode_length(e);
  return lengths;
}

std::vector<int64_t> Dataset::time_steps() const {
  if (!time_index.empty()) return time_index;
  std::vector<int64_t> t(static_cast<std::size_t>(num_transitions()));
  for (int e = 0; e < num_episodes(); ++e)
    for (int64_t i = episode_begin(e); i < episode_end(e); ++i) t[i] = i - episode_begin(e);
  return t;
}

bool Dataset::time_steps_are_consecutive() const {
  if (time_index.empty()) return true;
  for (int e = 0; e < num_episodes(); ++e)
    for (int64_t i = episode_begin(e); i < episode_end(e); ++i)
      if (time_index[i] != i - episode_begin(e)) return false;
  return true;
}

double Dataset::episode_return(int e) const {
  return std::accumulate(rewards.begin() + episode_begin(e), rewards.begin() + episode_end(e), 0.0);
}

std::vector<double> Dataset::episode_returns() const {
  std::vector<double> returns(num_episodes());
  for (int e = 0; e < num_episodes(); ++e) returns[e] = episode_return(e);
  return returns;
}

namespace {

// Appends the rows of src below those of dst (both row-major, same width or dst empty).
void append_rows(RowMatrixF& dst, const RowMatrixF& src) {
  const Eigen::Index old_rows = dst.rows();
  if (old_rows == 0) {
    dst = src;
    return;
  }
  dst.conservativeResize(old_rows + src.rows(), Eigen::NoChange);
  dst.bottomRows(src.rows()) = src;
}

}  // namespace

void Dataset::append_episode(const Episode& ep) {
  const Eigen::Index t = ep.observations.rows();
  require(t > 0, "append_episode: empty episode");
  // 0 rows: an (s, a)-only episode.
  const bool ep_next = ep.next_observations.rows() > 0;
  require(!ep_next || (ep.next_observations.rows() == t &&
                       ep.next_observations.cols() == ep.observations.cols()),
          "append_episode: next_observations is {}x{}, observations {}x{}",
          ep.next_observations.rows(), ep.next_observations.cols(), t, ep.observations.cols());
  require(num_transitions() == 0 || ep_next == has_next_observations(),
          "append_episode: the episode {} next observations and the dataset {}",
          ep_next ? "has" : "has no", has_next_observations() ? "has" : "has none");
  require(static_cast<Eigen::Index>(ep.rewards.size()) == t,
          "append_episode: {} rewards for {} observations", ep.rewards.size(), t);
  if (num_transitions() > 0 || observations.cols() > 0) {
    require(ep.observations.cols() == observations.cols(),
            "append_episode: obs_dim {} differs from the dataset's {}", ep.observations.cols(),
            observations.cols());
  }
  if (action_kind == ActionKind::kDiscrete) {
    require(static_cast<Eigen::Index>(ep.actions.size()) == t && ep.continuous_actions.size() == 0,
            "append_episode: a discrete dataset needs {} discrete actions (got {}, and {} "
            "continuous values)",
            t, ep.actions.size(), ep.continuous_actions.size());
  } else {
    require(ep.continuous_actions.rows() == t && ep.actions.empty(),
            "append_episode: a continuous dataset needs {} action rows (got {}, and {} discrete)",
            t, ep.continuous_actions.rows(), ep.actions.size());
    if (num_transitions() > 0) {
      require(ep.continuous_actions.cols() == continuous_actions.cols(),
              "append_episode: act_dim {} differs from the dataset's {}",
              ep.continuous_actions.cols(), continuous_actions.cols());
    }
  }
  require(ep.time_steps.empty() || static_cast<Eigen::Index>(ep.time_steps.size()) == t,
          "append_episode: {} time steps for {} observations", ep.time_steps.size(), t);
  // One side with a time index, the other without: spell out 0, 1, ... for the one without.
  const bool indexed = !ep.time_steps.empty() || !time_index.empty();
  if (!ep.time_steps.empty() && time_index.empty()) time_index = time_steps();
  if (indexed) {
    if (ep.time_steps.empty()) {
      for (Eigen::Index i = 0; i < t; ++i) time_index.push_back(i);
    } else {
      time_index.insert(time_index.end(), ep.time_steps.begin(), ep.time_steps.end());
    }
  }
  if (observations.rows() == 0) observations.resize(0, ep.observations.cols());
  if (next_observations.rows() == 0) next_observations.resize(0, ep.observations.cols());
  append_rows(observations, ep.observations);
  if (ep_next) append_rows(next_observations, ep.next_observations);
  if (action_kind == ActionKind::kDiscrete) {
    actions.insert(actions.end(), ep.actions.begin(), ep.actions.end());
  } else {
    append_rows(continuous_actions, ep.continuous_actions);
  }
  rewards.insert(rewards.end(), ep.rewards.begin(), ep.rewards.end());
  terminated.insert(terminated.end(), t, 0);
  truncated.insert(truncated.end(), t, 0);
  terminated.back() = ep.terminated ? 1 : 0;
  // Neither flag: the episode was cut off, which is a truncation for bootstrapping purposes.
  truncated.back() = (ep.truncated || !ep.terminated) ? 1 : 0;
  if (episode_starts.empty()) episode_starts.push_back(0);
  episode_starts.push_back(num_transitions());
}

Episode Dataset::episode(int e) const {
  require(e >= 0 && e < num_episodes(), "episode {} out of range [0, {})", e, num_episodes());
  const int64_t b = episode_begin(e), t = episode_length(e);
  Episode ep;
  ep.observations = observations.middleRows(b, t);
  if (has_next_observations()) {
    ep.next_observations = next_observations.middleRows(b, t);
  } else {
    ep.next_observations.resize(0, observations.cols());
  }
  if (action_kind == ActionKind::kDiscrete) {
    ep.actions.assign(actions.begin() + b, actions.begin() + b + t);
  } else {
    ep.continuous_actions = continuous_actions.middleRows(b, t);
  }
  ep.rewards.assign(rewards.begin() + b, rewards.begin() + b + t);
  ep.terminated = terminated[b + t - 1] != 0;
  ep.truncated = truncated[b + t - 1] != 0;
  if (!time_index.empty()) ep.time_steps.assign(time_index.begin() + b, time_index.begin() + b + t);
  return ep;
}

Dataset Dataset::empty_like() const {
  Dataset out;
  out.env_id = env_id;
  out.action_kind = action_kind;
  out.num_actions = num_actions;
  out.action_low = action_low;
  out.action_high = action_high;
  out.observations.resize(0, observations.cols());
  out.next_observations.resize(0, observations.cols());
  if (action_kind == ActionKind::kContinuous) out.continuous_actions.resize(0, act_dim());
  return out;
}

Dataset Dataset::subset(std::span<const int> episode_ids) const {
  Dataset out = empty_like();
  int64_t total = 0;
  for (int e : episode_ids) {
    require(e >= 0 && e < num_episodes(), "subset: episode {} out of range [0, {})", e,
            num_episodes());
    total += episode_length(e);
  }
  // Copy row blocks straight into preallocated storage: subsets are taken once per split/fold
  // and can be large.
  const int d = obs_dim();
  const bool next = has_next_observations();
  out.observations.resize(total, d);
  out.next_observations.resize(next ? total : 0, d);
  if (action_kind == ActionKind::kContinuous) out.continuous_actions.resize(total, act_dim());
  out.actions.reserve(action_kind == ActionKind::kDiscrete ? total : 0);
  out.rewards.reserve(total);
  out.terminated.reserve(total);
  out.truncated.reserve(total);
  out.time_index.reserve(time_index.empty() ? 0 : total);
  out.episode_starts.reserve(episode_ids.size() + 1);
  int64_t row = 0;
  for (int e : episode_ids) {
    const int64_t b = episode_begin(e), t = episode_length(e);
    out.observations.middleRows(row, t) = observations.middleRows(b, t);
    if (next) out.next_observations.middleRows(row, t) = next_observations.middleRows(b, t);
    if (action_kind == ActionKind::kDiscrete) {
      out.actions.insert(out.actions.end(), actions.begin() + b, actions.begin() + b + t);
    } else {
      out.continuous_actions.middleRows(row, t) = continuous_actions.middleRows(b, t);
    }
    out.rewards.insert(out.rewards.end(), rewards.begin() + b, rewards.begin() + b + t);
    out.terminated.insert(out.terminated.end(), terminated.begin() + b, terminated.begin() + b + t);
    out.truncated.insert(out.truncated.end(), truncated.begin() + b, truncated.begin() + b + t);
    if (!time_index.empty())
      out.time_index.insert(out.time_index.end(), time_index.begin() + b,
                            time_index.begin() + b + t);
    row += t;
    out.episode_starts.push_back(row);
  }
  return out;
}

Dataset Dataset::first_n_episodes(int n) const {
  std::vector<int> ids(std::max(0, std::min(n, num_episodes())));
  std::iota(ids.begin(), ids.end(), 0);
  return subset(ids);
}

Dataset subsample_episodes(const Dataset& data, int every, int offset) {
  require(every >= 1, "subsample: every must be >= 1, got {}", every);
  require(offset >= 0 && offset < every, "subsample: offset must be in [0, {}), got {}", every,
          offset);
  if (every == 1) return data;
  const std::vector<int64_t> t_all = data.time_steps();
  const bool next = data.has_next_observations();
  Dataset out = data.empty_like();
  for (int e = 0; e < data.num_episodes(); ++e) {
    const int64_t b = data.episode_begin(e), end = data.episode_end(e);
    require(end - b > offset, "subsample: episode {} has {} steps; offset {} keeps none of them", e,
            end - b, offset);
    std::vector<int64_t> rows;
    for (int64_t i = b + offset; i < end; i += every) rows.push_back(i);
    const Eigen::Index k = static_cast<Eigen::Index>(rows.size());
    Episode ep;
    ep.observations.resize(k, data.obs_dim());
    ep.next_observations.resize(next ? k : 0, data.obs_dim());
    if (data.action_kind == ActionKind::kContinuous)
      ep.continuous_actions.resize(k, data.act_dim());
    for (Eigen::Index j = 0; j < k; ++j) {
      const int64_t i = rows[j];
      ep.observations.row(j) = data.observations.row(i);
      if (next) ep.next_observations.row(j) = data.next_observations.row(i);
      if (data.action_kind == ActionKind::kDiscrete) {
        ep.actions.push_back(data.actions[i]);
      } else {
        ep.continuous_actions.row(j) = data.continuous_actions.row(i);
      }
      ep.rewards.push_back(data.rewards[i]);
      ep.time_steps.push_back(t_all[i]);
    }
    // Flags sit on an episode's last row only: they survive when that row is kept; a fragment
    // that stops earlier is truncated (append_episode's rule for neither flag).
    const bool last_kept = rows.back() == end - 1;
    ep.terminated = last_kept && data.terminated[end - 1];
    ep.truncated = last_kept && data.truncated[end - 1];
    out.append_episode(ep);
  }
  if (out.time_steps_are_consecutive()) out.time_index.clear();  // nothing was left out
  return out;
}

Dataset without_next_observations(Dataset data) {
  data.next_observations.resize(0, data.obs_dim());
  return data;
}

void require_next_observations(const Dataset& data, std::string_view who) {
  require(data.has_next_observations(),
          "{} needs next observations (s'); the dataset has none (an (s, a)-only dataset)", who);
}

}  // namespace batchirl
