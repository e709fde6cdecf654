// Shared fixtures of the il tests (header-only; not part of the library).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <filesystem>

#include "batchirl/core/rng.h"
#include "batchirl/data/dataset.h"
#include "batchirl/data/split.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/methods/method.h"
#include "batchirl/rl/rollout.h"

namespace batchirl::il::fixtures {

// Episodes of i.i.d. N(0,1) states with action = [s[label_dim] > 0] and linear dynamics
// s' = A s + B onehot(a) (A, B drawn from dynamics_seed, the same for every `seed`).
inline Dataset synthetic(int episodes, int length, int obs_dim, int num_actions, uint64_t seed,
                         int label_dim = 1, uint64_t dynamics_seed = 1000) {
  Pcg64 dyn(dynamics_seed), rng(seed);
  Eigen::MatrixXd A(obs_dim, obs_dim), B(obs_dim, num_actions);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = 0.5 * dyn.normal();
  for (Eigen::Index i = 0; i < B.size(); ++i) B.data()[i] = dyn.normal();
  Dataset ds;
  ds.env_id = "Synthetic-v0";
  ds.num_actions = num_actions;
  ds.observations.resize(0, obs_dim);
  ds.next_observations.resize(0, obs_dim);
  for (int e = 0; e < episodes; ++e) {
    Episode ep;
    ep.observations.resize(length, obs_dim);
    ep.next_observations.resize(length, obs_dim);
    for (int t = 0; t < length; ++t) {
      Eigen::VectorXd s(obs_dim);
      for (int d = 0; d < obs_dim; ++d) s[d] = rng.normal();
      // Two actions: the sign; more: the sign picks 0/1, a coin adds 2 (still a function of s).
      int a = s[label_dim] > 0 ? 1 : 0;
      if (num_actions > 2 && s[0] > 0.5) a = 2;
      Eigen::VectorXd next = A * s + B.col(a);
      ep.observations.row(t) = s.transpose().cast<float>();
      ep.next_observations.row(t) = next.transpose().cast<float>();
      ep.actions.push_back(a);
      ep.rewards.push_back(0.0);
    }
    ep.truncated = true;
    ds.append_episode(ep);
  }
  return ds;
}

// Box-action episodes: i.i.d. N(0,1) states (obs_dim ≥ 3) with the smooth expert
// a = (0.8 sin s0 + 0.3 s1, 0.5 s2 − 0.2 s0 s1) plus N(0, noise²) per dimension, and
// s' = 0.9 s (dynamics play no part in BC). The noise is the floor of any regression's MSE.
inline Dataset smooth_box(int episodes, int length, int obs_dim, double noise, uint64_t seed) {
  Pcg64 rng(seed);
  Dataset ds;
  ds.env_id = "SyntheticBox-v0";
  ds.action_kind = ActionKind::kContinuous;
  ds.observations.resize(0, obs_dim);
  ds.next_observations.resize(0, obs_dim);
  ds.continuous_actions.resize(0, 2);
  for (int e = 0; e < episodes; ++e) {
    Episode ep;
    ep.observations.resize(length, obs_dim);
    ep.next_observations.resize(length, obs_dim);
    ep.continuous_actions.resize(length, 2);
    for (int t = 0; t < length; ++t) {
      Eigen::VectorXd s(obs_dim);
      for (int d = 0; d < obs_dim; ++d) s[d] = rng.normal();
      ep.observations.row(t) = s.transpose().cast<float>();
      ep.next_observations.row(t) = (0.9 * s).transpose().cast<float>();
      ep.continuous_actions(t, 0) =
          static_cast<float>(0.8 * std::sin(s[0]) + 0.3 * s[1] + noise * rng.normal());
      ep.continuous_actions(t, 1) =
          static_cast<float>(0.5 * s[2] - 0.2 * s[0] * s[1] + noise * rng.normal());
      ep.rewards.push_back(0.0);
    }
    ep.truncated = true;
    ds.append_episode(ep);
  }
  return ds;
}

// A 4-state chain (one-hot observations): the expert always moves right (action 1) from states
// 0, 1, 2 to the goal 3, where the episode terminates; episodes start at 0, 1 or 2.
inline Dataset chain_demos(int episodes) {
  Dataset d;
  d.env_id = "";
  d.num_actions = 2;
  d.observations.resize(0, 4);
  d.next_observations.resize(0, 4);
  for (int e = 0; e < episodes; ++e) {
    Episode ep;
    const int start = e % 3;
    const int len = 3 - start;
    ep.observations = RowMatrixF::Zero(len, 4);
    ep.next_observations = RowMatrixF::Zero(len, 4);
    for (int t = 0; t < len; ++t) {
      ep.observations(t, start + t) = 1;
      ep.next_observations(t, start + t + 1) = 1;
      ep.actions.push_back(1);
      ep.rewards.push_back(0.0);
    }
    ep.terminated = true;
    d.append_episode(ep);
  }
  return d;
}

// The Q-network learners' CartPole check. The data: 3 episodes of the committed expert
// (CartPole-v0's Q-network, greedy) on CartPole-v1 from reset seed 100, split 70/30 with seed 3.
// The check: the learner's mean return over 10 episodes from reset seed 1000 exceeds 0.8 of the
// expert's on the same starts.
inline std::shared_ptr<const Policy> cartpole_expert() {
  return load_policy_file(std::filesystem::path(BATCHIRL_TEST_DATA) /
                          "../../models/experts/CartPole-v0/model.h5");
}
inline Split cartpole_expert_split() {
  auto env = make_env("CartPole-v1");
  RolloutSettings demo;
  demo.episodes = 3;
  demo.seed = 100;
  return split_episodes(collect_episodes(*env, *cartpole_expert(), demo), {0.7, 3});
}
inline void expect_near_cartpole_expert(const Policy& learner) {
  auto env = make_env("CartPole-v1");
  RolloutSettings eval;
  eval.episodes = 10;
  eval.seed = 1000;
  const double expert_return = rollout_returns(*env, *cartpole_expert(), eval).mean;
  EXPECT_GT(rollout_returns(*env, learner, eval).mean, 0.8 * expert_return)
      << "expert " << expert_return;
}

}  // namespace batchirl::il::fixtures
