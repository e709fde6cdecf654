// Action spaces, as Gymnasium has them, for the two kinds batchirl meets: Discrete(n) (indices
// 0..n-1) and a flat float32 Box(low, high, (dim,)). EnvSpec, Dataset and Policy each state theirs
// so that a stage can check what it is given (a discrete-only learner rejects Box data) instead
// of assuming integer actions.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/types.h"

namespace batchirl {

// Discrete: one index. Continuous: a Box of float values. (Dataset files spell them "discrete"
// and "continuous", see data/dataset.h.)
enum class ActionKind { kDiscrete, kContinuous };

// One action, not owned: a Discrete index or the values of a Box action. Trivially copyable and
// 16 bytes, so it travels in registers: Env::step(ActionView) costs what step(int) did.
class ActionView {
 public:
  static ActionView discrete(int index) {
    return ActionView(nullptr, index, ActionKind::kDiscrete);
  }
  static ActionView box(std::span<const float> values) {
    return ActionView(values.data(), static_cast<int32_t>(values.size()), ActionKind::kContinuous);
  }

  ActionKind kind() const { return kind_; }
  bool is_discrete() const { return kind_ == ActionKind::kDiscrete; }
  // Discrete only (check kind() first).
  int index() const { return n_; }
  // Box only: the values (empty for a Discrete view).
  std::span<const float> values() const {
    return is_discrete() ? std::span<const float>() : std::span<const float>(data_, n_);
  }
  // For messages: "2" or "[0.5, -1]".
  std::string describe() const;

 private:
  ActionView(const float* data, int32_t n, ActionKind kind) : data_(data), n_(n), kind_(kind) {}
  const float* data_;
  int32_t n_;  // Discrete: the index; Box: the number of values
  ActionKind kind_;
};

// n actions of one kind, stored as Dataset stores them: n indices (Discrete) or the n rows of
// values (Box). What Policy::act fills and Policy::log_prob reads.
struct ActionBatch {
  ActionKind kind = ActionKind::kDiscrete;
  std::vector<int32_t> indices;  // Discrete: n entries
  RowMatrixF values;             // Box: n x dim

  int64_t size() const {
    return kind == ActionKind::kDiscrete ? static_cast<int64_t>(indices.size()) : values.rows();
  }
  // Action i (a Box view points into values, so it lives as long as the batch is unchanged).
  ActionView at(int64_t i) const {
    return kind == ActionKind::kDiscrete
               ? ActionView::discrete(indices[i])
               : ActionView::box(
                     {values.data() + i * values.cols(), static_cast<std::size_t>(values.cols())});
  }
};

class ActionSpace {
 public:
  // Discrete(0): the placeholder of a spec or dataset that has not said yet.
  ActionSpace() = default;
  // Discrete(n), n >= 0 (Error if negative).
  static ActionSpace discrete(int n);
  // Box(low, high): equal lengths, no NaN, low <= high elementwise; ±inf allowed (Error else).
  static ActionSpace box(std::vector<float> low, std::vector<float> high);
  // Box with the same bounds in every dimension.
  static ActionSpace box(int dim, float low, float high);

  ActionKind kind() const { return kind_; }
  bool is_discrete() const { return kind_ == ActionKind::kDiscrete; }
  bool is_box() const { return kind_ == ActionKind::kContinuous; }
  // Discrete: n. Box: 0 (the convention of EnvSpec::num_actions and Dataset::num_actions).
  int n() const { return n_; }
  // Numbers per action: 1 for Discrete (the index), the Box's length.
  int dim() const { return is_discrete() ? 1 : static_cast<int>(low_.size()); }
  // Gymnasium's shape: () for Discrete, (dim,) for Box.
  std::vector<int> shape() const;
  // Box bounds (empty for Discrete).
  const std::vector<float>& low() const { return low_; }
  const std::vector<float>& high() const { return high_; }

  // Gymnasium's Space.contains: a Discrete index in [0, n), or a Box action of dim values each
  // within [low, high] (NaN is never contained).
  bool contains(ActionView action) const;
  // Box: clamps each value into [low, high] (numpy.clip), what a rollout does to a Gaussian
  // policy's unbounded draws before stepping. Error for Discrete or a wrong length.
  void clip(std::span<float> values) const;
  // Same kind and the same n (Discrete) or dim (Box); Box bounds may differ. The test a policy
  // must pass to act in an env: a Gaussian policy's support is unbounded, the env's Box is not.
  bool same_kind_and_size(const ActionSpace& other) const;

  // Gymnasium's repr, shortened: "Discrete(3)", "Box(-1, 1, (2,))" when every dimension has the
  // same bounds, else "Box([-1, -2], [1, 2], (2,))"; infinities as "inf".
  std::string describe() const;
  // Minari's space JSON (minari/serialization.py): {"type": "Discrete", "dtype": "int64",
  // "start": 0, "n": 3} or {"type": "Box", "dtype": "float32", "shape": [2], "low": [...],
  // "high": [...]}. JSON has no infinity: ±inf are written as the strings "Infinity" and
  // "-Infinity", the form data/minari_io's parse_json_allowing_infinity turns Python's into.
  nlohmann::json to_json() const;
  // Reads that form back; bounds may also be plain numbers or nested lists (flattened), a Box's
  // shape may be omitted, and a Discrete "start" must be 0 (absent means 0). Error naming the
  // field at fault.
  static ActionSpace from_json(const nlohmann::json& j);

  bool operator==(const ActionSpace&) const = default;

 private:
  ActionKind kind_ = ActionKind::kDiscrete;
  int n_ = 0;
  std::vector<float> low_, high_;
};

}  // namespace batchirl
