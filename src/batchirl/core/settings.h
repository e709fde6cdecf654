// One way for every settings struct to read and write itself as JSON (and so as TOML, see
// core/toml_json.h). Declare the fields once, beside the struct:
//
//   struct FooSettings { int batch_size = 64; double lr = 3e-4; FooMode mode = FooMode::kA; };
//   BATCHIRL_ENUM(FooMode, {FooMode::kA, "a"}, {FooMode::kB, "b"})
//   BATCHIRL_SETTINGS(FooSettings, batch_size, lr, mode)
//
// and read a table with `settings_from_json<FooSettings>(j, "file.toml: foo")`. Reading keeps the
// default of every missing key and fails with one line naming the full path for an unknown key
// ("file.toml: foo: unknown key 'bacth_size'"), a wrong type ("file.toml: foo.lr: wrong type
// ("x")") or an unknown enum value ("file.toml: foo.mode: unknown value 'c' (expected a or b)").
// If an ADL-visible `void validate(const FooSettings&)` exists it runs after reading, and its
// Error is prefixed with the path. Nested settings structs nest as tables.
//
// Why not NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT alone: it ignores unknown keys, its type
// errors do not say which key, and NLOHMANN_JSON_SERIALIZE_ENUM maps an unknown string silently to
// the first value. The writer is nlohmann's own (NLOHMANN_JSON_TO); the reader adds the checks.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl::settings_detail {

// The path of the key being read, for messages. Thread-local so grids may read in parallel.
std::vector<std::string>& path_stack();
// "root: a.b.c" (or "root" at the top).
std::string current_path();
// Throws Error "<path>: unknown key 'k'" for the first key of j that is not in `known`.
void check_keys(const nlohmann::json& j, std::initializer_list<const char*> known);

class PathGuard {
 public:
  explicit PathGuard(std::string key) { path_stack().push_back(std::move(key)); }
  ~PathGuard() { path_stack().pop_back(); }
  PathGuard(const PathGuard&) = delete;
  PathGuard& operator=(const PathGuard&) = delete;
};

template <typename T>
concept HasValidate = requires(const T& t) { validate(t); };

template <typename T>
struct IsVector : std::false_type {};
template <typename T, typename A>
struct IsVector<std::vector<T, A>> : std::true_type {};

// JSON has no NaN: nlohmann writes NaN as null, so null reads back as NaN for floating fields.
// Integers must be integral JSON numbers within the field's range (nlohmann would truncate 1.5
// and wrap 2^32 + 64 silently); lists are read element by element with the same checks.
template <typename T>
void read_value(const nlohmann::json& j, T& out) {
  if constexpr (IsVector<T>::value) {
    if (!j.is_array()) fail("{}: wrong type ({}), expected a list", current_path(), j.dump());
    T values(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      PathGuard guard(fmt::format("[{}]", i));
      read_value(j[i], values[i]);
    }
    out = std::move(values);
    return;
  } else if constexpr (std::floating_point<T>) {
    if (j.is_null()) {
      out = std::numeric_limits<T>::quiet_NaN();
      return;
    }
    if (!j.is_number()) fail("{}: wrong type ({})", current_path(), j.dump());
  } else if constexpr (std::integral<T> && !std::same_as<T, bool>) {
    if (j.is_number_unsigned()) {
      if (j.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<T>::max()))
        fail("{}: {} is out of range (at most {})", current_path(), j.dump(),
             std::numeric_limits<T>::max());
    } else if (j.is_number_integer()) {
      const int64_t v = j.get<int64_t>();
      if constexpr (std::unsigned_integral<T>) {
        if (v < 0) fail("{}: must be >= 0, got {}", current_path(), j.dump());
      } else {
        if (v < static_cast<int64_t>(std::numeric_limits<T>::min()) ||
            v > static_cast<int64_t>(std::numeric_limits<T>::max()))
          fail("{}: {} is out of range ({} to {})", current_path(), j.dump(),
               std::numeric_limits<T>::min(), std::numeric_limits<T>::max());
      }
    } else {
      fail("{}: wrong type ({}), expected an integer", current_path(), j.dump());
    }
  }
  try {
    j.get_to(out);  // into the existing value: a nested struct keeps its own defaults
  } catch (const nlohmann::json::exception&) {
    fail("{}: wrong type ({})", current_path(), j.dump());
  }
}

template <typename T>
void read_field(const nlohmann::json& j, const char* key, T& out) {
  auto it = j.find(key);
  if (it == j.end()) return;
  PathGuard guard(key);
  read_value(*it, out);
}

// Re-throws a validate() message with the path in front. A message naming its field first
// ("lambda: must be >= 0", or the older "tril settings: lambda must be >= 0") puts the field on
// the path: "run.toml: tril.lambda: must be >= 0".
[[noreturn]] void fail_validation(const std::string& message);

template <typename T>
void run_validate(const T& value) {
  if constexpr (HasValidate<T>) {
    try {
      validate(value);
    } catch (const Error& e) {
      fail_validation(e.what());
    }
  }
}

[[noreturn]] void fail_enum(const nlohmann::json& j, const std::vector<std::string>& names);

}  // namespace batchirl::settings_detail

namespace batchirl {

// Reads a settings struct from a JSON object (missing keys keep T{}'s defaults). `where` names
// the source, e.g. "run.toml: dsfn" or "config.toml".
template <typename T>
T settings_from_json(const nlohmann::json& j, std::string_view where, T base = T{}) {
  auto& stack = settings_detail::path_stack();
  std::vector<std::string> saved;
  saved.swap(stack);
  stack.emplace_back(where);
  try {
    settings_detail::read_value(j, base);
  } catch (...) {
    stack.swap(saved);
    throw;
  }
  stack.swap(saved);
  return base;
}

template <typename T>
nlohmann::json settings_to_json(const T& value) {
  return nlohmann::json(value);
}

}  // namespace batchirl

#define BATCHIRL_SETTINGS_KEY_(field) #field,
#define BATCHIRL_SETTINGS_READ_(field) \
  ::batchirl::settings_detail::read_field(nlohmann_json_j, #field, nlohmann_json_t.field);

// to_json / from_json for a settings struct; place it in the struct's namespace, after the struct.
#define BATCHIRL_SETTINGS(Type, ...)                                                         \
  inline void to_json(nlohmann::json& nlohmann_json_j, const Type& nlohmann_json_t) {        \
    NLOHMANN_JSON_EXPAND(NLOHMANN_JSON_PASTE(NLOHMANN_JSON_TO, __VA_ARGS__))                 \
  }                                                                                          \
  inline void from_json(const nlohmann::json& nlohmann_json_j, Type& nlohmann_json_t) {      \
    if (!nlohmann_json_j.is_object())                                                        \
      ::batchirl::fail("{}: must be a table, got {}",                                        \
                       ::batchirl::settings_detail::current_path(), nlohmann_json_j.dump()); \
    ::batchirl::settings_detail::check_keys(                                                 \
        nlohmann_json_j,                                                                     \
        {NLOHMANN_JSON_EXPAND(NLOHMANN_JSON_PASTE(BATCHIRL_SETTINGS_KEY_, __VA_ARGS__))});   \
    NLOHMANN_JSON_EXPAND(NLOHMANN_JSON_PASTE(BATCHIRL_SETTINGS_READ_, __VA_ARGS__))          \
    ::batchirl::settings_detail::run_validate(nlohmann_json_t);                              \
  }

// Strict string <-> enum mapping: an unknown string is an Error naming the path and the choices.
#define BATCHIRL_ENUM(Type, ...)                                                           \
  inline const std::vector<std::pair<Type, std::string>>& batchirl_enum_table(Type*) {     \
    static const std::vector<std::pair<Type, std::string>> table{__VA_ARGS__};             \
    return table;                                                                          \
  }                                                                                        \
  inline void to_json(nlohmann::json& j, const Type& value) {                              \
    for (const auto& [v, name] : batchirl_enum_table(static_cast<Type*>(nullptr)))         \
      if (v == value) {                                                                    \
        j = name;                                                                          \
        return;                                                                            \
      }                                                                                    \
    j = nullptr;                                                                           \
  }                                                                                        \
  inline void from_json(const nlohmann::json& j, Type& value) {                            \
    std::vector<std::string> names;                                                        \
    for (const auto& [v, name] : batchirl_enum_table(static_cast<Type*>(nullptr))) {       \
      if (j.is_string() && j.get_ref<const std::string&>() == name) {                      \
        value = v;                                                                         \
        return;                                                                            \
      }                                                                                    \
      names.push_back(name);                                                               \
    }                                                                                      \
    ::batchirl::settings_detail::fail_enum(j, names);                                      \
  }

namespace batchirl {

// The name of an enum value declared with BATCHIRL_ENUM, and the value of a name (Error naming
// `what` and the choices if unknown).
template <typename E>
std::string enum_name(E value) {
  for (const auto& [v, name] : batchirl_enum_table(static_cast<E*>(nullptr)))
    if (v == value) return name;
  return "?";
}

template <typename E>
E parse_enum(const std::string& name, std::string_view what) {
  return settings_from_json<E>(nlohmann::json(name), what);
}

}  // namespace batchirl
