// batchirl's plain CSV layout for demonstrations: one transition per line, easy to write from any
// tool and to read by eye. Format (documented in the README):
//   # key=value lines (optional): env_id, action_kind (discrete|continuous), num_actions
//   episode,t,obs_0..obs_{d-1},action,reward,terminated,truncated,next_obs_0..next_obs_{d-1}
// Continuous datasets use action_0..action_{k-1} in place of action. Without any next_obs_
// column the file is an (s, a)-only dataset (Dataset::has_next_observations), and one is
// written so. Box action bounds are not
// part of the format: they read back as unbounded.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "batchirl/data/dataset.h"

namespace batchirl {

// Columns may come in any order; unknown columns are ignored. Rows of one episode must be
// contiguous with t >= 0 strictly increasing; terminated/truncated may be set only on an
// episode's last row (an episode with neither is stored as truncated). Where t skips a step in
// some episode (subsampled demonstrations), the t column becomes Dataset::time_index; where it
// rises by 1 in every episode (the only layout older versions read) the index is empty, as it
// always was, whatever t an episode starts at. Without num_actions, it is max + 1. Errors name
// the file, line and column.
Dataset read_csv(const std::filesystem::path& path);

// The field rules every CSV reader here shares: a line split at commas (no quoting), each field
// trimmed of spaces and tabs, and of a trailing '\r' (CRLF files).
std::string_view trim_csv_field(std::string_view s);
std::vector<std::string_view> split_csv_fields(std::string_view line);

// The CSV text of a dataset (floats in shortest round-trip form, so reading it back is exact);
// the t column is the time index (0, 1, ... per episode when it is empty).
std::string to_csv(const Dataset& dataset);
// Writes to_csv(dataset) atomically.
void write_csv(const std::filesystem::path& path, const Dataset& dataset);

}  // namespace batchirl
