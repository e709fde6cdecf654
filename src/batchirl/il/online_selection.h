// Online selection's scorer and its record, shared by the Q-network learners (train_q_network)
// and TRIL/BC (train_tril). Online selection is not batch (methods/run_settings.h,
// OnlineSelectionSettings): every `every` steps (and at the last) `score` rates the current
// network by the mean return of its greedy policy in the simulator, and training returns the
// best-rated weights, not the last.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"

namespace batchirl::il {

struct QSelectionScore {
  double score = 0;
  int64_t env_steps = 0;  // simulator steps the rating took
};
// Off when every = 0.
struct QSelection {
  int64_t every = 0;
  std::function<QSelectionScore(const nn::Network<float>& network, const nn::Normalizer& norm)>
      score;
};

// The step and score of each rating, the step whose weights the model holds and the simulator
// steps the ratings took. Empty when selection is off.
struct SelectionRecord {
  std::vector<int64_t> steps;
  std::vector<double> scores;
  int64_t selected_step = -1;
  int64_t env_steps = 0;
  bool empty() const { return steps.empty(); }
  // Records the rating of `step`; true when that step becomes the selected one (>=: ties go to the
  // later, as the reference's `if returns >= best_eval_returns`). Error naming `who` if the score
  // is not finite.
  bool add(int64_t step, const QSelectionScore& rating, std::string_view who);
  double selected_score() const;  // NaN while empty
};

// As a model file's history holds it ({"steps", "scores", "selected_step", "env_steps"}; a
// non-finite score as null); from_json fails naming `where`.
nlohmann::json selection_to_json(const SelectionRecord& r);
SelectionRecord selection_from_json(const nlohmann::json& j, const std::string& where);

}  // namespace batchirl::il
