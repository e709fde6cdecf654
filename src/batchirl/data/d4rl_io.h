// D4RL's flat HDF5 layout (Fu et al. 2020, github.com/Farama-Foundation/D4RL): one file, root
// datasets of length N concatenated over episodes; episodes end where terminals or timeouts is
// set. Facts about the layout: shared/notes/environments-and-data.md §4a.
#pragma once

#include <filesystem>

#include "batchirl/data/dataset.h"

namespace batchirl {

// Reads observations (N,d), actions (N,) or (N,k), rewards (N,) or (N,1), terminals (N,),
// optional timeouts (N,) and next_observations (N,d), and batchirl's optional metadata/
// (env_id, action_kind, num_actions, max_episode_steps). Without metadata/action_kind, rank-1
// integer-valued actions >= 0 mean discrete with num_actions = max + 1, anything else
// continuous. Without next_observations, s' = observations[i+1] inside an episode; the
// timeout (or file-end) transition, whose s' was never recorded, is dropped and its
// predecessor becomes the truncated end; a terminal transition gets s' = s (never bootstrapped
// from). Without timeouts, metadata/max_episode_steps (if present) marks step
// max_episode_steps-1 of each episode as a timeout, as D4RL's loader does. The result is
// validated; every problem is an Error naming the file and field/row. D4RL has no action
// bounds: continuous actions read back as an unbounded Box. batchirl's optional timesteps (N,)
// integers is Dataset::time_index; absent, or 0, 1, ... in every episode, the index is empty.
// timesteps without next_observations is an (s, a)-only dataset (Dataset::has_next_observations):
// every row kept, no s' derived.
Dataset read_d4rl(const std::filesystem::path& path);

// Writes every field above (next_observations when the dataset has them, bools as h5py's enum,
// gzip-compressed), rewards as float32 when every reward is exactly a float32, else float64, and
// timesteps (int64) when the time index is not 0, 1, ... in every episode or the dataset is
// (s, a)-only (so it reads back as one). Atomic.
void write_d4rl(const std::filesystem::path& path, const Dataset& dataset);

}  // namespace batchirl
