// Fixtures shared by the DSFN and feature-expectation tests (header-only; not part of the
// library): a tabular chain MDP with its exact μ, small feature maps and policies, CartPole
// helpers, and a DSFN model whose output is a known constant.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/data/dataset.h"
#include "batchirl/irl/dsfn.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl::irl::testing {

// Chain of n states, actions 0 = left (max(s−1, 0)) and 1 = right (s+1); right from the last
// state terminates. Observation: onehot(s).
struct Chain {
  int n = 5;
  int next(int s, int a) const { return a == 0 ? std::max(s - 1, 0) : s + 1; }
  bool terminal(int s, int a) const { return a == 1 && s == n - 1; }
};

inline int state_of(const RowMatrixF& obs, Eigen::Index row) {
  Eigen::Index s = 0;
  obs.row(row).maxCoeff(&s);
  return static_cast<int>(s);
}

// φ(s,a) = onehot(s·|A| + a): tabular features, so μ(s,a) is a row of (I − γP^π)^{-1}.
class TabularFeatures : public FeatureMap {
 public:
  TabularFeatures(int n, int na) : n_(n), na_(na) {}
  int dim() const override { return n_ * na_; }
  int num_actions() const override { return na_; }
  int obs_dim() const override { return n_; }
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override {
    out = RowMatrixD::Zero(obs.rows(), dim());
    for (Eigen::Index i = 0; i < obs.rows(); ++i) out(i, state_of(obs, i) * na_ + actions[i]) = 1;
  }
  std::string name() const override { return "tabular"; }

 private:
  int n_, na_;
};

// π(right|s) = lo + (hi − lo)·s/(n−1).
class ChainPolicy : public Policy {
 public:
  ChainPolicy(int n, double lo, double hi) : n_(n), lo_(lo), hi_(hi) {}
  int num_actions() const override { return 2; }
  int obs_dim() const override { return n_; }
  double right(int s) const { return lo_ + (hi_ - lo_) * s / (n_ - 1); }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.resize(obs.rows(), 2);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const double r = right(state_of(obs, i));
      probs(i, 0) = static_cast<float>(1.0 - r);
      probs(i, 1) = static_cast<float>(r);
    }
  }
  std::string name() const override { return "chain"; }

 private:
  int n_;
  double lo_, hi_;
};

// Exact μ^π(s,a) for the chain (row s·2+a), solving (I − γM)μ = I with M[(s,a),(s′,a′)] =
// π(a′|s′) when (s,a) → s′ does not terminate.
inline Eigen::MatrixXd chain_exact_mu(const Chain& c, const ChainPolicy& pi, double gamma) {
  const int m = 2 * c.n;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(m, m);
  for (int s = 0; s < c.n; ++s)
    for (int a = 0; a < 2; ++a) {
      if (c.terminal(s, a)) continue;
      const int s2 = c.next(s, a);
      M(2 * s + a, 2 * s2) = 1.0 - pi.right(s2);
      M(2 * s + a, 2 * s2 + 1) = pi.right(s2);
    }
  return (Eigen::MatrixXd::Identity(m, m) - gamma * M)
      .partialPivLu()
      .solve(Eigen::MatrixXd::Identity(m, m));
}

// Episodes from uniform start states under a uniformly random behaviour policy (off-policy for
// ChainPolicy), cut by a time limit (truncated) or by termination.
inline Dataset chain_dataset(const Chain& c, int episodes, int time_limit, uint64_t seed) {
  Pcg64 rng(seed);
  Dataset ds;
  ds.env_id = "Chain";
  ds.num_actions = 2;
  ds.observations.resize(0, c.n);
  ds.next_observations.resize(0, c.n);
  for (int e = 0; e < episodes; ++e) {
    Episode ep;
    ep.observations = RowMatrixF::Zero(time_limit, c.n);
    ep.next_observations = RowMatrixF::Zero(time_limit, c.n);
    int s = static_cast<int>(rng.below(static_cast<uint64_t>(c.n))), t = 0;
    for (; t < time_limit; ++t) {
      const int a = static_cast<int>(rng.below(2));
      ep.observations(t, s) = 1.0f;
      ep.actions.push_back(a);
      ep.rewards.push_back(0.0);
      if (c.terminal(s, a)) {  // s′ is never read for a terminal transition; leave it 0
        ep.terminated = true;
        ++t;
        break;
      }
      s = c.next(s, a);
      ep.next_observations(t, s) = 1.0f;
    }
    ep.truncated = !ep.terminated;
    ep.observations.conservativeResize(t, Eigen::NoChange);
    ep.next_observations.conservativeResize(t, Eigen::NoChange);
    ds.append_episode(ep);
  }
  return ds;
}

// CartPole: φ(s,a) = [(tanh(s_j/scale_j) + 1)/2 for j < 4, onehot(a)] ∈ [0,1]^6.
class CartPoleFeatures : public FeatureMap {
 public:
  int dim() const override { return 6; }
  int num_actions() const override { return 2; }
  int obs_dim() const override { return 4; }
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override {
    static const double scale[4] = {1.0, 1.0, 0.1, 1.0};
    out = RowMatrixD::Zero(obs.rows(), 6);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      for (int j = 0; j < 4; ++j) out(i, j) = 0.5 * (std::tanh(obs(i, j) / scale[j]) + 1.0);
      out(i, 4 + actions[i]) = 1.0;
    }
  }
  std::string name() const override { return "cartpole6"; }
};

// A stochastic balancing policy: π(right|s) = sigmoid(k·(θ + 0.5·θ̇ + 0.05·x + 0.1·ẋ)).
class CartPoleHandPolicy : public Policy {
 public:
  explicit CartPoleHandPolicy(double k = 30.0) : k_(k) {}
  int num_actions() const override { return 2; }
  int obs_dim() const override { return 4; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.resize(obs.rows(), 2);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const double u = obs(i, 2) + 0.5 * obs(i, 3) + 0.05 * obs(i, 0) + 0.1 * obs(i, 1);
      const double p = 1.0 / (1.0 + std::exp(-k_ * u));
      probs(i, 1) = static_cast<float>(p);
      probs(i, 0) = 1.0f - probs(i, 1);
    }
  }
  std::string name() const override { return "cartpole_hand"; }

 private:
  double k_;
};

// A model with zero weights and head bias b: μθ(s,a) = output_scale·b[a·d..a·d+d) for every s.
inline DsfnModel constant_model(int obs_dim, int num_actions, int dim, const Eigen::VectorXf& bias,
                                double gamma, double output_scale) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  arch.parts.push_back(nn::mlp_part("mu", {8}, num_actions * dim));
  nn::Network<float> net(arch);  // all zeros
  net.bias(0, 1) = bias;
  nn::Normalizer norm;
  norm.mean = Eigen::VectorXd::Zero(obs_dim);
  norm.std = Eigen::VectorXd::Ones(obs_dim);
  return DsfnModel(std::move(net), std::move(norm), num_actions, dim, gamma, output_scale);
}

}  // namespace batchirl::irl::testing
