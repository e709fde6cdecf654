// Helpers shared by the Double DQN tests (header-only; not part of the library).
#pragma once

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "batchirl/core/types.h"
#include "batchirl/rl/policy.h"

namespace batchirl::rl::test_util {

inline bool same_bits(const Eigen::VectorXf& a, const Eigen::VectorXf& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
}

inline std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("batchirl_dqn_" + std::to_string(::getpid()) + "_" + name);
}

// A behaviour model over one-dimensional observations: state k = (int) obs(i, 0) has the
// probabilities in row k of the table.
class TablePolicy : public Policy {
 public:
  explicit TablePolicy(RowMatrixF table) : table_(std::move(table)) {}
  int num_actions() const override { return static_cast<int>(table_.cols()); }
  int obs_dim() const override { return 1; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.resize(obs.rows(), table_.cols());
    for (Eigen::Index i = 0; i < obs.rows(); ++i)
      probs.row(i) = table_.row(static_cast<Eigen::Index>(obs(i, 0)));
  }
  std::string name() const override { return "table"; }

 private:
  RowMatrixF table_;
};

}  // namespace batchirl::rl::test_util
