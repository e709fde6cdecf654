#include "batchirl/core/action_space.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "batchirl/core/error.h"

namespace batchirl {

std::string ActionView::describe() const {
  if (is_discrete()) return fmt::format("{}", n_);
  return fmt::format("[{}]", fmt::join(values(), ", "));
}

ActionSpace ActionSpace::discrete(int n) {
  require(n >= 0, "action space: Discrete({}) needs n >= 0", n);
  ActionSpace s;
  s.n_ = n;
  return s;
}

ActionSpace ActionSpace::box(std::vector<float> low, std::vector<float> high) {
  require(low.size() == high.size(), "action space: Box low has {} values, high {}", low.size(),
          high.size());
  for (std::size_t i = 0; i < low.size(); ++i) {
    // Written so that NaN fails too.
    require(low[i] <= high[i], "action space: Box dimension {}: low {} is not <= high {}", i,
            low[i], high[i]);
  }
  ActionSpace s;
  s.kind_ = ActionKind::kContinuous;
  s.low_ = std::move(low);
  s.high_ = std::move(high);
  return s;
}

ActionSpace ActionSpace::box(int dim, float low, float high) {
  require(dim >= 0, "action space: Box dimension {} is negative", dim);
  return box(std::vector<float>(dim, low), std::vector<float>(dim, high));
}

std::vector<int> ActionSpace::shape() const {
  return is_discrete() ? std::vector<int>{} : std::vector<int>{dim()};
}

bool ActionSpace::contains(ActionView action) const {
  if (action.kind() != kind_) return false;
  if (is_discrete()) return action.index() >= 0 && action.index() < n_;
  const std::span<const float> v = action.values();
  if (v.size() != low_.size()) return false;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!(v[i] >= low_[i] && v[i] <= high_[i])) return false;
  }
  return true;
}

void ActionSpace::clip(std::span<float> values) const {
  require(is_box(), "action space: clip needs a Box, this is {}", describe());
  require(values.size() == low_.size(), "action space: clip got {} values for {}", values.size(),
          describe());
  for (std::size_t i = 0; i < values.size(); ++i) {
    values[i] = std::min(std::max(values[i], low_[i]), high_[i]);
  }
}

bool ActionSpace::same_kind_and_size(const ActionSpace& other) const {
  return kind_ == other.kind_ && n_ == other.n_ && dim() == other.dim();
}

std::string ActionSpace::describe() const {
  if (is_discrete()) return fmt::format("Discrete({})", n_);
  const std::string shape = fmt::format("({},)", dim());
  const bool uniform = !low_.empty() && std::all_of(low_.begin(), low_.end(), [&](float v) {
    return v == low_[0];
  }) && std::all_of(high_.begin(), high_.end(), [&](float v) { return v == high_[0]; });
  if (uniform) return fmt::format("Box({}, {}, {})", low_[0], high_[0], shape);
  return fmt::format("Box([{}], [{}], {})", fmt::join(low_, ", "), fmt::join(high_, ", "), shape);
}

namespace {

nlohmann::json bound_json(float v) {
  if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
  return static_cast<double>(v);
}

float bound_value(const nlohmann::json& v, const char* field) {
  if (v.is_number()) return static_cast<float>(v.get<double>());
  if (v.is_string()) {
    const std::string& s = v.get_ref<const std::string&>();
    if (s == "Infinity") return std::numeric_limits<float>::infinity();
    if (s == "-Infinity") return -std::numeric_limits<float>::infinity();
  }
  fail("action space: Box {}: expected a number or \"Infinity\"/\"-Infinity\", got {}", field,
       v.dump());
}

// Bounds as numpy's tolist() gives them: a number (shape ()), a list, or nested lists.
void flatten_bounds(const nlohmann::json& v, const char* field, std::vector<float>& out) {
  if (v.is_array()) {
    for (const auto& x : v) flatten_bounds(x, field, out);
  } else {
    out.push_back(bound_value(v, field));
  }
}

}  // namespace

nlohmann::json ActionSpace::to_json() const {
  nlohmann::json j;
  j["type"] = is_discrete() ? "Discrete" : "Box";
  if (is_discrete()) {
    j["dtype"] = "int64";
    j["start"] = 0;
    j["n"] = n_;
  } else {
    j["dtype"] = "float32";
    j["shape"] = shape();
    j["low"] = nlohmann::json::array();
    j["high"] = nlohmann::json::array();
    for (float v : low_) j["low"].push_back(bound_json(v));
    for (float v : high_) j["high"].push_back(bound_json(v));
  }
  return j;
}

ActionSpace ActionSpace::from_json(const nlohmann::json& j) {
  require(j.is_object() && j.contains("type") && j.at("type").is_string(),
          "action space: expected an object with a \"type\", got {}", j.dump());
  const std::string type = j.at("type").get<std::string>();
  if (type == "Discrete") {
    require(j.contains("n") && j.at("n").is_number_integer(),
            "action space: Discrete needs an integer \"n\", got {}", j.dump());
    const int64_t n = j.at("n").get<int64_t>();
    require(n > 0 && n <= std::numeric_limits<int>::max(),
            "action space: Discrete n = {} must be > 0", n);
    if (j.contains("start")) {
      require(j.at("start").is_number_integer() && j.at("start").get<int64_t>() == 0,
              "action space: Discrete start {} is not 0 (batchirl's indices start at 0)",
              j.at("start").dump());
    }
    return discrete(static_cast<int>(n));
  }
  require(type == "Box", "action space: type '{}' is not supported (Discrete or Box only)", type);
  require(j.contains("low") && j.contains("high"), "action space: Box needs \"low\" and \"high\"");
  std::vector<float> low, high;
  flatten_bounds(j.at("low"), "low", low);
  flatten_bounds(j.at("high"), "high", high);
  if (j.contains("shape")) {
    require(j.at("shape").is_array(), "action space: Box shape {} is not a list",
            j.at("shape").dump());
    int64_t size = 1;
    for (const auto& d : j.at("shape")) {
      require(d.is_number_integer() && d.get<int64_t>() >= 0,
              "action space: Box shape {} is not a list of sizes", j.at("shape").dump());
      size *= d.get<int64_t>();
    }
    require(static_cast<int64_t>(low.size()) == size && static_cast<int64_t>(high.size()) == size,
            "action space: Box shape {} needs {} bounds, got {} low and {} high",
            j.at("shape").dump(), size, low.size(), high.size());
  }
  return box(std::move(low), std::move(high));
}

}  // namespace batchirl
