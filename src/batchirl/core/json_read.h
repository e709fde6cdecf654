// Reading JSON that batchirl wrote (result.json, progress.json, policy files) without letting
// nlohmann's exceptions escape as internal errors.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

namespace batchirl {

// nlohmann's exception text without its "[json.exception.type_error.302] " prefix.
std::string json_error_text(const nlohmann::json::exception& e);

// Throws Error "<where>: <json_error_text(e)>".
[[noreturn]] void throw_json_error(const std::string& where, const nlohmann::json::exception& e);

// Runs read(); a nlohmann exception it throws (a wrong type, a missing key) becomes Error
// "<where>: <what>" (exit code 2) instead of escaping as an internal error (exit code 3).
template <typename F>
auto reading_json(const std::string& where, F&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const nlohmann::json::exception& e) {
    throw_json_error(where, e);
  }
}

// JSON cannot hold NaN or ±inf (nlohmann writes null): a number as JSON, null where it is not
// finite, and back, null read as if_null.
inline nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
inline double number_or(const nlohmann::json& j, double if_null) {
  return j.is_null() ? if_null : j.get<double>();
}

}  // namespace batchirl
