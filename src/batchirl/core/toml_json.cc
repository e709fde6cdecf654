#include "batchirl/core/toml_json.h"

#include <toml++/toml.h>

#include <cmath>
#include <sstream>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"

namespace batchirl {
namespace {

nlohmann::json node_to_json(const toml::node& node) {
  if (const auto* t = node.as_table()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [key, value] : *t) out[std::string(key.str())] = node_to_json(value);
    return out;
  }
  if (const auto* a = node.as_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& value : *a) out.push_back(node_to_json(value));
    return out;
  }
  if (const auto* v = node.as_integer()) return v->get();
  if (const auto* v = node.as_floating_point()) return v->get();
  if (const auto* v = node.as_boolean()) return v->get();
  if (const auto* v = node.as_string()) return v->get();
  fail("TOML dates and times are not supported in configurations");
}

std::string toml_key(const std::string& key) {
  bool bare = !key.empty();
  for (char c : key) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) bare = false;
  }
  return bare ? key : nlohmann::json(key).dump();
}

std::string toml_value(const nlohmann::json& v) {
  if (v.is_number_float()) {
    double x = v.get<double>();
    if (std::isnan(x)) return "nan";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    std::string s = nlohmann::json(x).dump();
    // TOML floats need a fraction or exponent.
    if (s.find_first_of(".eE") == std::string::npos) s += ".0";
    return s;
  }
  if (v.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) s += ", ";
      s += toml_value(v[i]);
    }
    return s + "]";
  }
  return v.dump();  // strings (JSON escapes are valid TOML basic-string escapes), ints, bools
}

void emit(const nlohmann::json& object, const std::string& path, std::ostringstream& out) {
  for (const auto& [key, value] : object.items()) {
    if (value.is_null() || value.is_object()) continue;
    out << toml_key(key) << " = " << toml_value(value) << "\n";
  }
  for (const auto& [key, value] : object.items()) {
    if (!value.is_object()) continue;
    std::string child = path.empty() ? toml_key(key) : path + "." + toml_key(key);
    out << "\n[" << child << "]\n";
    emit(value, child, out);
  }
}

}  // namespace

nlohmann::json parse_toml_as_json(const std::string& text, const std::string& source) {
  try {
    toml::table table = toml::parse(text, source);
    return node_to_json(table);
  } catch (const toml::parse_error& e) {
    fail("{}: line {} column {}: {}", source, e.source().begin.line, e.source().begin.column,
         e.description());
  }
}

nlohmann::json load_toml_as_json(const std::filesystem::path& path) {
  return parse_toml_as_json(read_text_file(path), path.string());
}

std::string json_to_toml(const nlohmann::json& object) {
  require(object.is_object(), "json_to_toml: expected an object");
  std::ostringstream out;
  emit(object, "", out);
  return out.str();
}

}  // namespace batchirl
