// What `batchirl data info` prints: counts, returns and the action space of a dataset, as text
// or as one JSON object.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/data/dataset.h"

namespace batchirl {

struct DatasetSummary {
  std::string env_id;
  int episodes = 0;
  int64_t transitions = 0;
  int obs_dim = 0;
  ActionKind action_kind = ActionKind::kDiscrete;
  int num_actions = 0;                     // discrete
  int act_dim = 0;                         // 1 for discrete
  double return_mean = 0, return_std = 0;  // undiscounted, population std
  double return_min = 0, return_max = 0;
  int64_t length_min = 0, length_max = 0;
  double length_mean = 0;
  int64_t terminated = 0, truncated = 0;  // episodes ending so (both may count one episode)
  bool time_index = false;                // the time index skips steps (Dataset::time_index)
  int64_t last_time_step = 0;             // the largest t stored (time_index only)
  bool next_observations = true;          // false: an (s, a)-only dataset
};

DatasetSummary summarize(const Dataset& dataset);
std::string to_text(const DatasetSummary& summary);
nlohmann::ordered_json to_json(const DatasetSummary& summary);

}  // namespace batchirl
