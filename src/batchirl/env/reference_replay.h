// Replays a Gymnasium reference CSV (shared/reference/README.md format) against an Env: for each
// row, set the row's state with elapsed = t, step once with its action, and compare next_state
// (bit for bit), reward, terminated, truncated and, where the file has them, obs and next_obs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "batchirl/env/env.h"

namespace batchirl {

struct ReplayReport {
  int64_t rows_checked = 0;
  int64_t mismatches = 0;                     // rows with at least one differing field
  std::vector<std::string> first_mismatches;  // descriptions of the first few such rows
};

// Replays every row of the CSV at path on env. Throws Error naming the file and line for a
// malformed file: empty, missing columns, wrong state/obs width for the env, wrong number of
// fields, non-numbers, booleans other than 0/1, out-of-range actions.
ReplayReport replay_reference_csv(Env& env, const std::string& path, std::size_t max_reported = 5);
// The same on a fresh make_env(env_id).
ReplayReport replay_reference_csv(const std::string& env_id, const std::string& path,
                                  std::size_t max_reported = 5);

}  // namespace batchirl
