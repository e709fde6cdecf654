// One exception type for every user-facing failure: a one-line message that names the file, line
// or field at fault. The CLI prints it and exits with code 2; nothing else catches it silently.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace batchirl {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws Error with a fmt-formatted message: fail("{}: line {}: bad value", path, line).
template <typename... Args>
[[noreturn]] void fail(fmt::format_string<Args...> format, Args&&... args) {
  throw Error(fmt::format(format, std::forward<Args>(args)...));
}

// Throws Error(message) unless condition holds.
template <typename... Args>
void require(bool condition, fmt::format_string<Args...> format, Args&&... args) {
  if (!condition) throw Error(fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace batchirl
