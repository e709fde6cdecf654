#include "batchirl/core/settings.h"

#include <fmt/ranges.h>

#include <cctype>

namespace batchirl::settings_detail {

std::vector<std::string>& path_stack() {
  thread_local std::vector<std::string> stack;
  return stack;
}

std::string current_path() {
  const auto& stack = path_stack();
  if (stack.empty()) return "settings";
  // "file.toml" + dsfn + lr -> "file.toml: dsfn.lr"; "grid.toml: irl" + dsfn -> "grid.toml: irl.dsfn".
  std::string out = stack.front();
  for (std::size_t i = 1; i < stack.size(); ++i) {
    if (stack[i].front() == '[')
      ;  // a list index follows its key directly: hidden[1]
    else if (i > 1 || out.find(':') != std::string::npos)
      out += ".";
    else if (!out.empty())
      out += ": ";
    out += stack[i];
  }
  return out;
}

void check_keys(const nlohmann::json& j, std::initializer_list<const char*> known) {
  for (const auto& [key, value] : j.items()) {
    bool ok = false;
    for (const char* k : known) ok = ok || key == k;
    if (!ok) fail("{}: unknown key '{}'", current_path(), key);
  }
}

void fail_validation(const std::string& message) {
  std::string msg = message;
  bool named = false;  // an "X settings: " prefix says that a field name follows
  if (const auto p = msg.find(" settings: "); p != std::string::npos &&
                                              msg.find_first_of(" :") == msg.find(' ') && p < 32) {
    msg = msg.substr(p + 11);
    named = true;
  }
  std::size_t n = 0;
  auto field_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '[' ||
           c == ']';
  };
  while (n < msg.size() && field_char(msg[n])) ++n;
  const bool colon = n > 0 && msg.compare(n, 2, ": ") == 0;
  const bool space = named && n > 0 && n < msg.size() && msg[n] == ' ';
  if (!std::isalpha(static_cast<unsigned char>(msg[0])) || !(colon || space))
    fail("{}: {}", current_path(), message);
  PathGuard guard(msg.substr(0, n));
  fail("{}: {}", current_path(), msg.substr(n + (colon ? 2 : 1)));
}

void fail_enum(const nlohmann::json& j, const std::vector<std::string>& names) {
  std::string choices;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) choices += i + 1 == names.size() ? " or " : ", ";
    choices += names[i];
  }
  if (!j.is_string()) fail("{}: wrong type ({}), expected {}", current_path(), j.dump(), choices);
  fail("{}: unknown value '{}' (expected {})", current_path(), j.get<std::string>(), choices);
}

}  // namespace batchirl::settings_detail
