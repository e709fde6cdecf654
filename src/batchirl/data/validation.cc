#include "batchirl/data/validation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/core/limits.h"

namespace batchirl {

namespace {

void check_finite_rows(const RowMatrixF& m, std::string_view source, std::string_view field) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      const float v = m(i, j);
      if (!std::isfinite(v))
        fail("{}: {} row {} column {}: value {} is not finite", source, field, i, j, v);
    }
  }
}

}  // namespace

void validate(const Dataset& ds, std::string_view source) {
  const int64_t n = ds.num_transitions();
  require(n > 0, "{}: dataset is empty (no transitions)", source);
  require(ds.obs_dim() > 0, "{}: observations have no columns", source);
  require(ds.observations.rows() == n, "{}: observations has {} rows, rewards {}", source,
          ds.observations.rows(), n);
  // 0 rows: an (s, a)-only dataset (Dataset::has_next_observations).
  require(ds.next_observations.rows() == 0 ||
              (ds.next_observations.rows() == n && ds.next_observations.cols() == ds.obs_dim()),
          "{}: next_observations is {}x{}, observations {}x{}", source, ds.next_observations.rows(),
          ds.next_observations.cols(), n, ds.obs_dim());
  require(static_cast<int64_t>(ds.terminated.size()) == n,
          "{}: terminated has {} entries, expected {}", source, ds.terminated.size(), n);
  require(static_cast<int64_t>(ds.truncated.size()) == n,
          "{}: truncated has {} entries, expected {}", source, ds.truncated.size(), n);

  if (ds.action_kind == ActionKind::kDiscrete) {
    require(ds.num_actions > 0, "{}: discrete dataset needs num_actions > 0 (got {})", source,
            ds.num_actions);
    require(static_cast<int64_t>(ds.actions.size()) == n, "{}: actions has {} entries, expected {}",
            source, ds.actions.size(), n);
    require(ds.continuous_actions.size() == 0,
            "{}: discrete dataset also has {} continuous action values", source,
            ds.continuous_actions.size());
    require(ds.action_low.empty() && ds.action_high.empty(),
            "{}: discrete dataset has Box action bounds", source);
    for (int64_t i = 0; i < n; ++i) {
      const int32_t a = ds.actions[i];
      if (a < 0 || a >= ds.num_actions) {
        fail("{}: actions row {}: action {} outside [0, {})", source, i, a, ds.num_actions);
      }
    }
  } else {
    require(ds.num_actions == 0, "{}: continuous dataset has num_actions = {} (expected 0)", source,
            ds.num_actions);
    require(ds.continuous_actions.rows() == n && ds.continuous_actions.cols() > 0,
            "{}: continuous actions are {}x{}, expected {} rows and >= 1 column", source,
            ds.continuous_actions.rows(), ds.continuous_actions.cols(), n);
    require(ds.actions.empty(), "{}: continuous dataset also has {} discrete actions", source,
            ds.actions.size());
    check_finite_rows(ds.continuous_actions, source, "actions");
    const std::size_t k = static_cast<std::size_t>(ds.continuous_actions.cols());
    require(ds.action_low.size() == ds.action_high.size() &&
                (ds.action_low.empty() || ds.action_low.size() == k),
            "{}: action bounds have {} low and {} high values for {} action columns", source,
            ds.action_low.size(), ds.action_high.size(), k);
    for (std::size_t j = 0; j < ds.action_low.size(); ++j) {
      if (!(ds.action_low[j] <= ds.action_high[j])) {
        fail("{}: action bounds column {}: low {} is not <= high {}", source, j, ds.action_low[j],
             ds.action_high[j]);
      }
    }
  }

  check_finite_rows(ds.observations, source, "observations");
  check_finite_rows(ds.next_observations, source, "next_observations");
  for (int64_t i = 0; i < n; ++i) {
    if (!std::isfinite(ds.rewards[i])) {
      fail("{}: rewards row {}: value {} is not finite", source, i, ds.rewards[i]);
    }
    if (ds.terminated[i] > 1)
      fail("{}: terminated row {}: value {} is not 0/1", source, i, ds.terminated[i]);
    if (ds.truncated[i] > 1)
      fail("{}: truncated row {}: value {} is not 0/1", source, i, ds.truncated[i]);
  }

  const auto& starts = ds.episode_starts;
  require(starts.size() >= 2, "{}: episode_starts has {} entries (need >= 2)", source,
          starts.size());
  require(starts.front() == 0, "{}: episode_starts[0] is {}, expected 0", source, starts.front());
  require(starts.back() == n, "{}: episode_starts ends at {}, expected {} transitions", source,
          starts.back(), n);
  for (std::size_t e = 0; e + 1 < starts.size(); ++e) {
    if (starts[e + 1] <= starts[e]) {
      fail("{}: episode_starts not strictly increasing at episode {} ({} then {})", source, e,
           starts[e], starts[e + 1]);
    }
    const int64_t last = starts[e + 1] - 1;
    for (int64_t i = starts[e]; i < last; ++i) {
      if (ds.terminated[i] || ds.truncated[i]) {
        fail("{}: {} row {}: set inside episode {} (rows {}..{}); only its last row may end it",
             source, ds.terminated[i] ? "terminated" : "truncated", i, e, starts[e], last);
      }
    }
    if (!ds.terminated[last] && !ds.truncated[last]) {
      fail("{}: row {}: last transition of episode {} has neither terminated nor truncated set",
           source, last, e);
    }
  }
  if (ds.time_index.empty()) return;
  require(static_cast<int64_t>(ds.time_index.size()) == n,
          "{}: time_index has {} entries, expected {}", source, ds.time_index.size(), n);
  for (std::size_t e = 0; e + 1 < starts.size(); ++e) {
    for (int64_t i = starts[e]; i < starts[e + 1]; ++i) {
      if (ds.time_index[i] < 0)
        fail("{}: time_index row {}: t = {} is negative", source, i, ds.time_index[i]);
      if (i > starts[e] && ds.time_index[i] <= ds.time_index[i - 1]) {
        fail(
            "{}: time_index row {}: t = {} does not follow t = {} (must increase within episode "
            "{})",
            source, i, ds.time_index[i], ds.time_index[i - 1], e);
      }
    }
  }
}

std::vector<int32_t> discrete_actions_from_floats(std::span<const double> values, int num_actions,
                                                  std::string_view source, std::string_view field) {
  std::vector<int32_t> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (!std::isfinite(v)) fail("{}: {} row {}: value {} is not finite", source, field, i, v);
    if (v != std::floor(v)) {
      fail("{}: {} row {}: discrete action {} is not an integer", source, field, i, v);
    }
    if (v < 0 || v > std::numeric_limits<int32_t>::max() || (num_actions > 0 && v >= num_actions)) {
      if (num_actions > 0) {
        fail("{}: {} row {}: action {} outside [0, {})", source, field, i, v, num_actions);
      }
      fail("{}: {} row {}: action {} is negative or too large", source, field, i, v);
    }
    if (num_actions <= 0 && v >= static_cast<double>(limits::kMaxActions)) {
      fail("{}: {} row {}: action {} is over the cap of {} actions", source, field, i, v,
           limits::kMaxActions);
    }
    out[i] = static_cast<int32_t>(v);
  }
  return out;
}

int checked_num_actions(int64_t declared, std::string_view source, std::string_view field) {
  require(declared >= 0, "{}: {}: {} actions, must be >= 1", source, field, declared);
  require(declared <= limits::kMaxActions, "{}: {}: {} actions is over the cap of {}", source,
          field, declared, limits::kMaxActions);
  return static_cast<int>(declared);
}

int resolve_num_actions(int declared, const std::vector<int32_t>& actions) {
  if (declared > 0 || actions.empty()) return declared;
  return *std::max_element(actions.begin(), actions.end()) + 1;
}

}  // namespace batchirl
