// Experiment configurations are TOML files; the settings structs read and write JSON. These two
// functions bridge them, so a [section] of a TOML file maps one to one onto a settings struct.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace batchirl {

// Parses a TOML file into JSON (tables → objects, arrays → arrays; nan/inf kept as doubles).
// Throws Error naming the file, line and column of a syntax error.
nlohmann::json load_toml_as_json(const std::filesystem::path& path);
// Same for TOML text; `source` names it in errors.
nlohmann::json parse_toml_as_json(const std::string& text, const std::string& source);

// Writes a JSON object as TOML: scalars and arrays first, then one [table] per nested object
// (recursively, as [a.b]). Nulls are skipped; NaN and infinities are written as nan / inf.
std::string json_to_toml(const nlohmann::json& object);

}  // namespace batchirl
