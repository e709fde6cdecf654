// Helpers shared by the experiment layer's tests (header-only; not part of the library).
#pragma once

#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "batchirl/core/error.h"
#include "batchirl/exp/experiment.h"

namespace batchirl::exp_test {

// An empty directory of its own under the system's temporary directory (name and pid).
inline std::filesystem::path fresh_dir(const std::string& name) {
  std::filesystem::path d =
      std::filesystem::temp_directory_path() / fmt::format("batchirl_{}_{}", name, ::getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// The message of the Error that parsing the grid j (as if read from `file`) throws ("" if none).
inline std::string parse_error(const nlohmann::json& j, const std::string& file = "grid.toml") {
  try {
    experiment_from_json(j, file);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace batchirl::exp_test
