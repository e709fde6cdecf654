#include "batchirl/il/online_selection.h"

#include <cmath>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"

namespace batchirl::il {

bool SelectionRecord::add(int64_t step, const QSelectionScore& rating, std::string_view who) {
  require(std::isfinite(rating.score), "{}: online selection: score {} at step {}", who,
          rating.score, step);
  const bool best = selected_step < 0 || rating.score >= selected_score();
  steps.push_back(step);
  scores.push_back(rating.score);
  env_steps += rating.env_steps;
  if (best) selected_step = step;
  return best;
}

double SelectionRecord::selected_score() const {
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i] == selected_step) return scores[i];
  return std::numeric_limits<double>::quiet_NaN();
}

nlohmann::json selection_to_json(const SelectionRecord& r) {
  nlohmann::json scores = nlohmann::json::array();
  for (double x : r.scores) scores.push_back(finite_or_null(x));
  return {{"steps", r.steps},
          {"scores", scores},
          {"selected_step", r.selected_step},
          {"env_steps", r.env_steps}};
}

SelectionRecord selection_from_json(const nlohmann::json& j, const std::string& where) {
  SelectionRecord r;
  try {
    r.steps = j.at("steps").get<std::vector<int64_t>>();
    for (const auto& x : j.at("scores"))
      r.scores.push_back(number_or(x, std::numeric_limits<double>::quiet_NaN()));
    r.selected_step = j.at("selected_step").get<int64_t>();
    r.env_steps = j.at("env_steps").get<int64_t>();
  } catch (const nlohmann::json::exception&) {
    fail("{}: online_selection: malformed", where);
  }
  require(r.steps.size() == r.scores.size(), "{}: online_selection: {} steps, {} scores", where,
          r.steps.size(), r.scores.size());
  return r;
}

}  // namespace batchirl::il
