// Hand-written policies for tests (header-only; not part of the library).
#pragma once

#include <string>
#include <vector>

#include "batchirl/rl/policy.h"

namespace batchirl::test_util {

// CartPole "push toward the pole's lean": right (1) when θ + 0.5·θ̇ > 0. Balances CartPole-v0 for
// the full 200 steps from Gymnasium's start states: a known-good demonstrator.
class LeanCartPolePolicy : public Policy {
 public:
  int num_actions() const override { return 2; }
  int obs_dim() const override { return 4; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.setZero(obs.rows(), 2);
    for (Eigen::Index i = 0; i < obs.rows(); ++i)
      probs(i, obs(i, 2) + 0.5f * obs(i, 3) > 0 ? 1 : 0) = 1;
  }
  std::string name() const override { return "lean"; }
};

// Always the same action (one-hot π), for any observation size.
class ConstantPolicy : public Policy {
 public:
  ConstantPolicy(int obs_dim, int num_actions, int action)
      : obs_dim_(obs_dim), num_actions_(num_actions), action_(action) {}
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.setZero(obs.rows(), num_actions_);
    probs.col(action_).setOnes();
  }
  std::string name() const override { return "constant"; }

 private:
  int obs_dim_, num_actions_, action_;
};

// Acts as `inner` and records every observation row it is asked about, so a test can see the
// states a rollout visited (episode k's start is row Σ_{j<k} length_j).
class RecordingPolicy : public Policy {
 public:
  explicit RecordingPolicy(const Policy& inner) : inner_(inner) {}
  int num_actions() const override { return inner_.num_actions(); }
  int obs_dim() const override { return inner_.obs_dim(); }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    for (Eigen::Index i = 0; i < obs.rows(); ++i)
      seen.emplace_back(obs.row(i).data(), obs.row(i).data() + obs.cols());
    inner_.probabilities(obs, probs);
  }
  std::string name() const override { return "recording"; }

  // The observation each episode started from, given the episode lengths of the rollout.
  std::vector<std::vector<float>> starts(const std::vector<int>& lengths) const {
    std::vector<std::vector<float>> out;
    std::size_t row = 0;
    for (int n : lengths) {
      out.push_back(seen.at(row));
      row += static_cast<std::size_t>(n);
    }
    return out;
  }

  mutable std::vector<std::vector<float>> seen;

 private:
  const Policy& inner_;
};

}  // namespace batchirl::test_util
