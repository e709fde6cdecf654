#include "batchirl/core/json_read.h"

#include "batchirl/core/error.h"

namespace batchirl {

std::string json_error_text(const nlohmann::json::exception& e) {
  std::string text = e.what();
  if (text.starts_with("[json.exception.")) {
    const std::size_t close = text.find("] ");
    if (close != std::string::npos) text.erase(0, close + 2);
  }
  return text;
}

void throw_json_error(const std::string& where, const nlohmann::json::exception& e) {
  fail("{}: {}", where, json_error_text(e));
}

}  // namespace batchirl
