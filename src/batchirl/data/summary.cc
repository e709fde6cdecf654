#include "batchirl/data/summary.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace batchirl {

DatasetSummary summarize(const Dataset& ds) {
  DatasetSummary s;
  s.env_id = ds.env_id;
  s.episodes = ds.num_episodes();
  s.transitions = ds.num_transitions();
  s.obs_dim = ds.obs_dim();
  s.action_kind = ds.action_kind;
  s.num_actions = ds.num_actions;
  s.act_dim = ds.act_dim();
  for (int64_t i = 0; i < s.transitions; ++i) {
    s.terminated += ds.terminated[i];
    s.truncated += ds.truncated[i];
  }
  s.time_index = !ds.time_steps_are_consecutive();
  s.next_observations = ds.has_next_observations();
  if (s.time_index)
    s.last_time_step = *std::max_element(ds.time_index.begin(), ds.time_index.end());
  if (s.episodes == 0) return s;
  const std::vector<double> returns = ds.episode_returns();
  const std::vector<int64_t> lengths = ds.episode_lengths();
  double sum = 0;
  for (double r : returns) sum += r;
  s.return_mean = sum / s.episodes;
  double sq = 0;
  for (double r : returns) sq += (r - s.return_mean) * (r - s.return_mean);
  s.return_std = std::sqrt(sq / s.episodes);
  s.return_min = *std::min_element(returns.begin(), returns.end());
  s.return_max = *std::max_element(returns.begin(), returns.end());
  s.length_min = *std::min_element(lengths.begin(), lengths.end());
  s.length_max = *std::max_element(lengths.begin(), lengths.end());
  s.length_mean = static_cast<double>(s.transitions) / s.episodes;
  return s;
}

std::string to_text(const DatasetSummary& s) {
  std::string out;
  auto line = [&]<typename... A>(fmt::format_string<A...> f, A&&... args) {
    out += fmt::format(f, std::forward<A>(args)...) + "\n";
  };
  line("env_id:        {}", s.env_id.empty() ? "(unknown)" : s.env_id);
  line("episodes:      {}", s.episodes);
  line("transitions:   {}", s.transitions);
  line("episode len:   mean {:.2f}, min {}, max {}", s.length_mean, s.length_min, s.length_max);
  line("return:        mean {:.6g}, std {:.6g}, min {:.6g}, max {:.6g}", s.return_mean,
       s.return_std, s.return_min, s.return_max);
  line("obs_dim:       {}", s.obs_dim);
  if (s.action_kind == ActionKind::kDiscrete) {
    line("actions:       discrete, {} actions", s.num_actions);
  } else {
    line("actions:       continuous, dim {}", s.act_dim);
  }
  line("terminated:    {} episodes", s.terminated);
  line("truncated:     {} episodes", s.truncated);
  if (s.time_index) line("time steps:    recorded, steps missing (largest t {})", s.last_time_step);
  if (!s.next_observations) line("next obs.:     none ((s, a) only: bc, edm and random run on it)");
  return out;
}

nlohmann::ordered_json to_json(const DatasetSummary& s) {
  nlohmann::ordered_json j;
  j["env_id"] = s.env_id;
  j["episodes"] = s.episodes;
  j["transitions"] = s.transitions;
  j["obs_dim"] = s.obs_dim;
  j["action_kind"] = action_kind_name(s.action_kind);
  j["num_actions"] = s.num_actions;
  j["act_dim"] = s.act_dim;
  j["return_mean"] = s.return_mean;
  j["return_std"] = s.return_std;
  j["return_min"] = s.return_min;
  j["return_max"] = s.return_max;
  j["length_mean"] = s.length_mean;
  j["length_min"] = s.length_min;
  j["length_max"] = s.length_max;
  j["terminated_episodes"] = s.terminated;
  j["truncated_episodes"] = s.truncated;
  j["time_index"] = s.time_index;
  j["next_observations"] = s.next_observations;
  return j;
}

}  // namespace batchirl
