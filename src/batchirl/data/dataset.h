// The in-memory demonstration set: episodes stored flat and contiguous (transition i is
// (s_i, a_i, r_i, s'_i) with Gymnasium's terminated/truncated kept apart), the form every
// learner reads. Readers and writers for D4RL, Minari and CSV live beside it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "batchirl/core/action_space.h"
#include "batchirl/core/types.h"

namespace batchirl {

// ActionKind (kDiscrete, kContinuous) is defined in core/action_space.h.

// "discrete" / "continuous", and back (throws Error on anything else).
const char* action_kind_name(ActionKind kind);
ActionKind parse_action_kind(const std::string& name);

// One episode as a value, for building datasets and for reading one back.
struct Episode {
  RowMatrixF observations;        // T x obs_dim
  RowMatrixF next_observations;   // T x obs_dim, or 0 rows for an (s, a)-only episode
  std::vector<int32_t> actions;   // discrete: T entries
  RowMatrixF continuous_actions;  // continuous: T x act_dim
  std::vector<double> rewards;    // T
  bool terminated = false;        // the last transition reached a terminal state
  bool truncated = false;         // the last transition was cut off (time limit, file end)
  // Original time step of each transition (T entries), or empty for 0, 1, ..., T-1 (see
  // Dataset::time_index).
  std::vector<int64_t> time_steps;
};

// Invariants (checked by validate()):
// * every episode has >= 1 transition; episode_starts = {0, ..., N}, strictly increasing;
// * terminated/truncated are 0 except on an episode's last transition, and that transition has
//   at least one of them set. An episode that simply stops (a fragment at the end of a file)
//   is stored as truncated: the MDP did not end there, so learners must bootstrap. Both flags may
//   be set (Gymnasium reports both when the terminal step is also the time-limit step); then
//   terminated wins for bootstrapping.
// * time_index, when not empty, has N entries, each >= 0 and strictly increasing within an
//   episode.
// * next_observations has N rows, or 0 rows: an (s, a)-only dataset (EDM's protocol keeps no s′;
//   a D4RL file with timesteps but no next_observations reads as one). Every episode agrees.
struct Dataset {
  std::string env_id;  // Gymnasium id if known, else ""
  ActionKind action_kind = ActionKind::kDiscrete;
  int num_actions = 0;                     // discrete: |A|; continuous: 0
  RowMatrixF observations;                 // N x obs_dim   (s)
  RowMatrixF next_observations;            // N x obs_dim   (s'), or 0 x obs_dim: none
  std::vector<int32_t> actions;            // discrete: N entries in [0, num_actions)
  RowMatrixF continuous_actions;           // continuous: N x act_dim (0 x 0 when discrete)
  std::vector<double> rewards;             // N
  std::vector<uint8_t> terminated;         // N, 0/1
  std::vector<uint8_t> truncated;          // N, 0/1
  std::vector<int64_t> episode_starts{0};  // E+1 offsets; episode e = [starts[e], starts[e+1])
  // The time step t at which each transition was recorded in its original episode (N entries),
  // or empty: t = 0, 1, 2, ... from each episode's first transition (every whole-episode
  // recording). It is set where steps are missing: subsampled demonstrations (every K-th step,
  // subsample_episodes) or a file whose t column skips steps. Each transition keeps its own
  // (s, a, r, s', flags), so s' is the state at t + 1, not the next stored transition's s.
  // Discounting uses it: μ_E weighs transition j by γ^(t_j - t_first), times Σ_{k<gap} γ^k for
  // the skipped steps it stands for (irl/feature_expectations.h).
  std::vector<int64_t> time_index;
  // Continuous: the Box bounds where the source gave them (act_dim values each), else empty for
  // unbounded. Not enforced on the actions: Gymnasium does not enforce them on step either.
  std::vector<float> action_low, action_high;

  int obs_dim() const { return static_cast<int>(observations.cols()); }
  // False for an (s, a)-only dataset (next_observations has 0 rows while there are transitions).
  // Learners that read s' call require_next_observations; BC and EDM run without it.
  bool has_next_observations() const { return next_observations.rows() == observations.rows(); }
  // Discrete: 1; continuous: columns of continuous_actions.
  int act_dim() const;
  // Discrete(num_actions), or Box(action_low, action_high) with ±inf for unknown bounds.
  ActionSpace action_space() const;
  // Sets action_kind, num_actions and the Box bounds from space (the actions are not touched).
  void set_action_space(const ActionSpace& space);
  int64_t num_transitions() const { return static_cast<int64_t>(rewards.size()); }
  int num_episodes() const { return static_cast<int>(episode_starts.size()) - 1; }
  int64_t episode_begin(int e) const { return episode_starts[e]; }
  int64_t episode_end(int e) const { return episode_starts[e + 1]; }
  int64_t episode_length(int e) const { return episode_end(e) - episode_begin(e); }
  std::vector<int64_t> episode_lengths() const;
  // time_index, or 0, 1, ... per episode when it is empty (N entries either way).
  std::vector<int64_t> time_steps() const;
  // True when every episode's steps are 0, 1, ..., T-1 (time_index empty or spelling that out):
  // nothing is missing and no writer needs to store the index.
  bool time_steps_are_consecutive() const;
  // Undiscounted sum of rewards of episode e, and of every episode.
  double episode_return(int e) const;
  std::vector<double> episode_returns() const;

  // Appends one episode; its flags go on its last transition. An episode with neither flag set
  // is stored as truncated (see above). Throws Error if shapes disagree with each other or with
  // the dataset (obs_dim, action kind, act_dim) or if the episode is empty.
  void append_episode(const Episode& episode);
  // Episode e as a value (copies).
  Episode episode(int e) const;
  // The episodes with the given ids, in the order given (ids may repeat). Throws Error if an id
  // is out of range.
  Dataset subset(std::span<const int> episode_ids) const;
  // The first min(n, E) episodes.
  Dataset first_n_episodes(int n) const;
  // An empty dataset with the same env_id, action space and dimensions.
  Dataset empty_like() const;
};

// Keeps the transitions at positions 0, every, 2·every, ... of each episode (IQ-Learn's
// `trajs[k][i][0::subsample_frequency]`, the strict-batch protocol's subsampling), each with its
// own (s, a, r, s', terminated, truncated) and its time step (time_index: the original t, so a
// whole recording's kept steps are t = 0, K, 2K, ...). The episode's last kept transition keeps
// its flags when it is the episode's last one; otherwise it is marked truncated, as any
// fragment that stops before the MDP ends (its s' is recorded, so learners bootstrap there).
// every = 1 returns the dataset unchanged. Error for every < 1.
// offset o (0 <= o < every) keeps positions o, o + every, ... instead: the same protocol with the
// other phase of the steps (IQ-Learn's loader has a per-trajectory random start index, commented
// out). Then each episode's first kept step is t = o, not its start state, and is recorded so.
// Error for an offset outside [0, every) or an episode of o steps or fewer (nothing kept).
Dataset subsample_episodes(const Dataset& dataset, int every, int offset = 0);

// The dataset with its next observations dropped: (s, a, r, flags, t) only, as EDM's protocol
// keeps (`batchirl demos --no-next-obs`, a grid's [demos] keep_next = false).
Dataset without_next_observations(Dataset dataset);

// Error "<who> needs next observations (s'); the dataset has none (an (s, a)-only dataset)" for
// a dataset without them. Every learner that reads s' calls it at its entry.
void require_next_observations(const Dataset& dataset, std::string_view who);

}  // namespace batchirl
