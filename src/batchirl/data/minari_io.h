// Minari's HDF5 layout (>= 0.5; minari.farama.org): a dataset directory with data/main_data.hdf5
// (one group episode_{id} per episode: observations T+1 rows, actions/rewards/terminations/
// truncations T rows) and data/metadata.json. Facts: shared/notes/environments-and-data.md §4b.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string_view>

#include "batchirl/data/dataset.h"

namespace batchirl {

// path may be the dataset directory (holding data/), its data/ directory, or main_data.hdf5.
// metadata.json is optional; when present its data_format must be "hdf5", total_episodes and
// total_steps must match the file, action_space (Discrete or Box) decides the action kind (a
// Discrete start is subtracted so actions are 0-based; a Box's low/high become the dataset's
// action bounds), and env_spec's "id" gives env_id.
// Without it, integer actions mean discrete (num_actions = max + 1) and float actions
// continuous. Episodes are ordered by their numeric id. Only Box/Discrete observations (one
// dataset, not Dict/Tuple groups) are supported. The result is validated.
Dataset read_minari(const std::filesystem::path& path);

// Writes dir/data/main_data.hdf5 and dir/data/metadata.json. The whole directory is built
// beside dir and renamed into place; an existing dir is replaced only if it is empty or holds
// a Minari dataset. Minari keeps one observation sequence per episode, so next_observations
// must equal the following row's observations inside every episode, and the time index must be
// 0, 1, ... in every episode (Error otherwise: Minari holds whole episodes only); an (s, a)-only
// dataset has no final observations to store (Error). A Box
// action_space carries the dataset's bounds (±Infinity where it has none).
// dataset_id is dir's name (with "-v0" appended unless it already ends in -v<N>).
void write_minari(const std::filesystem::path& dir, const Dataset& dataset);

// The directory holding main_data.hdf5 for any of the accepted path forms; Error if none.
std::filesystem::path minari_data_dir(const std::filesystem::path& path);

// JSON as Python's json.dumps writes it: the bare tokens Infinity, -Infinity and NaN (outside
// strings) become the strings "Infinity", "-Infinity", "NaN"; json_number() reads either form.
nlohmann::json parse_json_allowing_infinity(std::string_view text);
double json_number(const nlohmann::json& value);

}  // namespace batchirl
