// Helpers shared by the Double DQN tests (header-only; not part of the library).
#pragma once

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>

#include "batchirl/core/types.h"

namespace batchirl::rl::test_util {

inline bool same_bits(const Eigen::VectorXf& a, const Eigen::VectorXf& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
}

inline std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("batchirl_dqn_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace batchirl::rl::test_util
