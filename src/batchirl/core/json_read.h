// Reading JSON that batchirl wrote (result.json, progress.json, policy files) without letting
// nlohmann's exceptions escape as internal errors.
#pragma once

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

}  // namespace batchirl
