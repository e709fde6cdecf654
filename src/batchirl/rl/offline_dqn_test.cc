#include "batchirl/rl/offline_dqn.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/error.h"
#include "batchirl/env/env.h"
#include "batchirl/rl/dqn_test_util.h"

namespace batchirl::rl {
namespace {

using test_util::same_bits;
using test_util::TablePolicy;
using test_util::temp_path;

// A one-state self-loop, each transition its own episode; action k of episode i is i % 2 with
// reward rewards[k]. Episodes end by truncation (they bootstrap) or termination.
Dataset self_loop(bool terminated, std::vector<double> rewards = {1.0, 1.0}, float state = 0.3f) {
  Dataset d;
  d.env_id = "";
  d.num_actions = 2;
  d.observations.resize(0, 1);
  d.next_observations.resize(0, 1);
  for (int i = 0; i < 8; ++i) {
    Episode e;
    e.observations = RowMatrixF::Constant(1, 1, state);
    e.next_observations = RowMatrixF::Constant(1, 1, state);
    e.actions = {i % 2};
    e.rewards = {rewards[i % 2]};
    e.terminated = terminated;
    e.truncated = !terminated;
    d.append_episode(e);
  }
  return d;
}

OfflineDqnSettings small_offline() {
  OfflineDqnSettings s;
  s.hidden = {16};
  s.lr = 3e-3;
  s.batch_size = 16;
  s.tau = 0.05;
  s.quiet = true;
  return s;
}

TEST(OfflineDqn, TruncationBootstrapsTerminationDoesNot) {
  // Reward 1 for both actions: Q = 1 / (1 − γ) = 2 (γ = 0.5) if the episodes are truncated, 1 if
  // they terminate.
  OfflineDqnSettings s = small_offline();
  s.gamma = 0.5;
  s.max_iterations = 3000;
  s.val_loss_target = 0.0;  // run all iterations
  for (bool terminated : {false, true}) {
    const Dataset d = self_loop(terminated);
    OfflineResult res = train_offline(d, d, dataset_rewards(), s);
    RowMatrixF q;
    res.policy->q_values(RowMatrixF::Constant(1, 1, 0.3f), q);
    const float expected = terminated ? 1.0f : 2.0f;
    EXPECT_NEAR(q(0, 0), expected, 0.05) << "terminated=" << terminated;
    EXPECT_NEAR(q(0, 1), expected, 0.05) << "terminated=" << terminated;
  }
}

TEST(OfflineDqn, SupportConstraintKeepsTheBootstrapInsideTheSupport) {
  // One state; action 0 pays 0, action 1 pays 2, γ = 0.5, every transition bootstraps. The
  // behaviour model (π_b = 0.9 / 0.1, threshold 0.3) supports action 0 only.
  //   plain Double DQN: Q(1) = 2 + γ·Q(1) = 4 and Q(0) = 0 + γ·Q(1) = 2 (bootstraps from 1);
  //   constrained:      Q(0) = 0 + γ·Q(0) = 0 and Q(1) = 2 + γ·Q(0) = 2.
  const Dataset d = self_loop(false, {0.0, 2.0}, 0.0f);
  RowMatrixF table(1, 2);
  table << 0.9f, 0.1f;
  const auto behavior = std::make_shared<TablePolicy>(table);
  OfflineDqnSettings s = small_offline();
  s.gamma = 0.5;
  s.max_iterations = 4000;
  s.val_loss_target = 0.0;
  const RowMatrixF state = RowMatrixF::Zero(1, 1);
  RowMatrixF q;

  const OfflineResult plain = train_offline(d, d, dataset_rewards(), s, behavior);
  EXPECT_EQ(plain.acting, plain.policy);  // bcq_threshold 0: the behaviour model is ignored
  plain.policy->q_values(state, q);
  EXPECT_NEAR(q(0, 0), 2.0f, 0.1f);
  EXPECT_NEAR(q(0, 1), 4.0f, 0.1f);

  s.bcq_threshold = 0.3;
  EXPECT_THROW(train_offline(d, d, dataset_rewards(), s), Error);  // needs a behaviour model
  const OfflineResult constrained = train_offline(d, d, dataset_rewards(), s, behavior);
  constrained.policy->q_values(state, q);
  EXPECT_NEAR(q(0, 0), 0.0f, 0.1f);
  EXPECT_NEAR(q(0, 1), 2.0f, 0.1f);
  // The trained Q-network alone prefers the unsupported action; the policy to act with does not.
  RowMatrixF probs;
  constrained.policy->probabilities(state, probs);
  EXPECT_EQ(probs(0, 1), 1.0f);
  ASSERT_NE(constrained.acting, nullptr);
  EXPECT_EQ(constrained.acting->name(), "dqn+support");
  constrained.acting->probabilities(state, probs);
  EXPECT_EQ(probs(0, 0), 1.0f);
  // The validation loss uses the constrained targets too, so it is small for the constrained fit.
  EXPECT_LT(constrained.final_val_loss, 1e-3);
}

// Contextual bandit-like chain: s ∈ U(−1, 1)², s' independent of a, reward 1 for the action
// that matches the sign pattern of s, so argmax_a Q(s, a) = that action whatever γ is.
int known_best(float x0, float x1) { return x0 < 0 ? 0 : (x1 < 0 ? 1 : 2); }

Dataset random_chain(int episodes, uint64_t seed) {
  Pcg64 rng(seed);
  Dataset d;
  d.num_actions = 3;
  d.observations.resize(0, 2);
  d.next_observations.resize(0, 2);
  for (int e = 0; e < episodes; ++e) {
    const int T = 10;
    Episode ep;
    ep.observations.resize(T, 2);
    ep.next_observations.resize(T, 2);
    RowMatrixF s(1, 2);
    s << static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-1, 1));
    for (int t = 0; t < T; ++t) {
      ep.observations.row(t) = s.row(0);
      ep.actions.push_back(static_cast<int32_t>(rng.below(3)));
      ep.rewards.push_back(0.0);  // ignored: the callback supplies the reward
      s << static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-1, 1));
      ep.next_observations.row(t) = s.row(0);
    }
    ep.terminated = true;
    d.append_episode(ep);
  }
  return d;
}

TEST(OfflineDqn, LearnsKnownOptimalActionWithoutAnyEnvironment) {
  const Dataset train = random_chain(200, 1), validation = random_chain(60, 2);
  int calls = 0;
  RewardFn reward = [&](const Dataset& d, std::span<const int64_t> idx, std::span<double> out) {
    ++calls;
    for (std::size_t i = 0; i < idx.size(); ++i) {
      const auto row = d.observations.row(idx[i]);
      out[i] = d.actions[idx[i]] == known_best(row[0], row[1]) ? 1.0 : 0.0;
    }
  };
  OfflineDqnSettings s = small_offline();
  s.hidden = {64, 64};
  s.gamma = 0.5;
  s.max_iterations = 4000;
  s.val_loss_target = 1e-3;
  const int64_t envs_before = Env::instances_created();
  OfflineResult res = train_offline(train, validation, reward, s);
  // No simulator was created anywhere during the solve (the API takes none, and the counter in
  // the Env base class proves that nothing inside made one either).
  EXPECT_EQ(Env::instances_created(), envs_before);
  EXPECT_EQ(calls, 2);  // once per split
  EXPECT_FALSE(res.val_history.empty());
  EXPECT_EQ(res.val_history.front().first, s.val_check_every);
  // Greedy actions on fresh states match the known optimum.
  Pcg64 rng(99);
  RowMatrixF obs(500, 2), probs;
  for (int i = 0; i < obs.rows(); ++i)
    obs.row(i) << static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-1, 1));
  res.policy->probabilities(obs, probs);
  int right = 0;
  for (int i = 0; i < obs.rows(); ++i)
    right += probs(i, known_best(obs(i, 0), obs(i, 1))) == 1.0f ? 1 : 0;
  EXPECT_GT(right, 470) << "iterations " << res.iterations << " val loss " << res.final_val_loss;
}

TEST(OfflineDqn, StopsOnValidationLoss) {
  // Rewards of 0 everywhere: Q → 0 and the validation loss falls below 1e-2 quickly.
  const Dataset d = random_chain(20, 3);
  OfflineDqnSettings s = small_offline();
  s.val_check_every = 100;
  OfflineResult res = train_offline(d, d, dataset_rewards(), s);
  EXPECT_TRUE(res.converged);
  EXPECT_LT(res.final_val_loss, 1e-2);
  EXPECT_LT(res.iterations, s.max_iterations);
  EXPECT_EQ(res.iterations % 100, 0);
}

TEST(OfflineDqn, ResumeGivesIdenticalWeights) {
  const Dataset train = random_chain(30, 4), validation = random_chain(10, 5);
  OfflineDqnSettings s = small_offline();
  s.max_iterations = 600;
  s.val_check_every = 100;
  s.val_loss_target = 0.0;
  auto reward = [](const Dataset& d, std::span<const int64_t> idx, std::span<double> out) {
    for (std::size_t i = 0; i < idx.size(); ++i) out[i] = d.observations(idx[i], 0);
  };
  OfflineDqn whole(train, validation, reward, s);
  whole.run();
  const auto path = temp_path("offline_ckpt.h5");
  {
    OfflineDqn first(train, validation, reward, s);
    first.run(300);
    first.save_checkpoint(path);
  }
  auto second = OfflineDqn::resume(train, validation, reward, s, path);
  EXPECT_EQ(second->iterations(), 300);
  OfflineResult res = second->run();
  EXPECT_EQ(res.iterations, 600);
  EXPECT_TRUE(same_bits(whole.online_network().params(), second->online_network().params()));
  EXPECT_TRUE(same_bits(whole.target_network().params(), second->target_network().params()));
  // A different reward (hence train set) is refused, and so are other settings.
  auto other = [](const Dataset&, std::span<const int64_t>, std::span<double> out) {
    std::fill(out.begin(), out.end(), 1.0);
  };
  EXPECT_THROW(OfflineDqn::resume(train, validation, other, s, path), Error);
  OfflineDqnSettings longer = s;
  longer.max_iterations = 900;  // the run length may change ...
  EXPECT_NO_THROW(OfflineDqn::resume(train, validation, reward, longer, path));
  OfflineDqnSettings faster = s;
  faster.lr = 1e-2;  // ... the learning rate may not
  EXPECT_THROW(OfflineDqn::resume(train, validation, reward, faster, path), Error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace batchirl::rl
