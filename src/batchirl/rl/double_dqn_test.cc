#include "batchirl/rl/double_dqn.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/rl/rollout.h"
#include "batchirl/nn/losses.h"

namespace batchirl::rl {
namespace {

bool same_bits(const Eigen::VectorXf& a, const Eigen::VectorXf& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("batchirl_dqn_" + std::to_string(::getpid()) + "_" + name);
}

TEST(DoubleDqnTargets, OnlineArgmaxTargetValueAndTerminationOnly) {
  // Three transitions. Online Q picks a' (argmax), the target network values it.
  RowMatrixF q_online(3, 3), q_target(3, 3);
  q_online << 0.0f, 5.0f, 1.0f,     // a' = 1
      2.0f, 1.0f, 3.0f,             // a' = 2
      7.0f, 7.0f, 0.0f;             // tie → a' = 0
  q_target << 10.0f, 20.0f, 30.0f,  // the target's own max (30) must not be used
      1.0f, 2.0f, 4.0f, -1.0f, 8.0f, 9.0f;
  const std::vector<float> r{1.0f, 0.5f, -1.0f};
  // Row 0: terminated (no bootstrap). Row 1: truncated by a time limit — the dataset flag that
  // reaches the target is terminated = 0, so it bootstraps. Row 2: an ordinary step.
  const std::vector<uint8_t> terminated{1, 0, 0};
  Eigen::VectorXf y;
  double_dqn_targets(q_online, q_target, r, terminated, 0.5, y);
  EXPECT_FLOAT_EQ(y[0], 1.0f);
  EXPECT_FLOAT_EQ(y[1], 0.5f + 0.5f * 4.0f);
  EXPECT_FLOAT_EQ(y[2], -1.0f + 0.5f * -1.0f);

  // Huber on the chosen actions with PER weights: ½x² inside δ = 1, |x| − ½ beyond.
  RowMatrixF q(3, 3);
  q << 1.5f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f;
  const std::vector<int> actions{0, 2, 1};
  Eigen::VectorXf w(3);
  w << 1.0f, 0.5f, 2.0f;
  RowMatrixF dq;
  Eigen::VectorXf td;
  const double loss = nn::huber_selected<float>(q, actions, y, w, dq, td);
  // td = 0.5, -2.5, 1.5 → huber 0.125, 2.0, 1.0; weighted mean (0.125 + 1.0 + 2.0) / 3.
  EXPECT_NEAR(loss, (0.125 + 0.5 * 2.0 + 2.0 * 1.0) / 3.0, 1e-6);
  EXPECT_FLOAT_EQ(td[1], -2.5f);
  EXPECT_FLOAT_EQ(dq(1, 2), 0.5f * -1.0f / 3.0f);
  EXPECT_FLOAT_EQ(dq(1, 0), 0.0f);
}

// A one-state self-loop with reward 1 for both actions, each transition its own episode. If the
// episodes end by truncation, Q = 1 / (1 − γ) = 2 (γ = 0.5); if they terminate, Q = 1.
Dataset self_loop(bool terminated) {
  Dataset d;
  d.env_id = "";
  d.num_actions = 2;
  d.observations.resize(0, 1);
  d.next_observations.resize(0, 1);
  for (int i = 0; i < 8; ++i) {
    Episode e;
    e.observations = RowMatrixF::Constant(1, 1, 0.3f);
    e.next_observations = RowMatrixF::Constant(1, 1, 0.3f);
    e.actions = {i % 2};
    e.rewards = {1.0};
    e.terminated = terminated;
    e.truncated = !terminated;
    d.append_episode(e);
  }
  return d;
}

DqnSettings small_offline() {
  DqnSettings s;
  s.hidden = {16};
  s.lr = 3e-3;
  s.batch_size = 16;
  s.tau = 0.05;
  s.quiet = true;
  return s;
}

TEST(OfflineDqn, TruncationBootstrapsTerminationDoesNot) {
  DqnSettings s = small_offline();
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
  DqnSettings s = small_offline();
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
  DqnSettings s = small_offline();
  s.val_check_every = 100;
  OfflineResult res = train_offline(d, d, dataset_rewards(), s);
  EXPECT_TRUE(res.converged);
  EXPECT_LT(res.final_val_loss, 1e-2);
  EXPECT_LT(res.iterations, s.max_iterations);
  EXPECT_EQ(res.iterations % 100, 0);
}

TEST(OfflineDqn, ResumeGivesIdenticalWeights) {
  const Dataset train = random_chain(30, 4), validation = random_chain(10, 5);
  DqnSettings s = small_offline();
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
  // A different reward (hence train set) is refused.
  auto other = [](const Dataset&, std::span<const int64_t>, std::span<double> out) {
    std::fill(out.begin(), out.end(), 1.0);
  };
  EXPECT_THROW(OfflineDqn::resume(train, validation, other, s, path), Error);
  std::filesystem::remove(path);
}

TEST(OnlineDqn, LearnsCartPole) {
  auto env = make_env("CartPole-v0");
  DqnSettings s;
  s.hidden = {64, 64};
  s.lr = 1e-3;
  s.max_steps = 12000;
  s.learning_starts = 500;
  s.eps_fraction = 0.3;
  s.eval_every = 0;
  s.seed = 3;
  s.quiet = true;
  OnlineDqn dqn(*env, s);
  dqn.run();
  EXPECT_EQ(dqn.steps(), 12000);
  RolloutSettings rs;
  rs.episodes = 20;
  const ReturnStats r = rollout_returns(*env, *dqn.current_policy(), rs);
  EXPECT_GT(r.mean, 100.0) << "random play averages about 22";
}

TEST(OnlineDqn, ResumeGivesIdenticalWeights) {
  DqnSettings s;
  s.hidden = {32};
  s.max_steps = 2000;
  s.learning_starts = 200;
  s.eval_every = 700;
  s.eval_episodes = 2;
  s.buffer_capacity = 1500;  // the ring wraps before the end
  s.seed = 5;
  s.quiet = true;
  auto env_a = make_env("Acrobot-v1");
  OnlineDqn whole(*env_a, s);
  whole.run();
  const auto path = temp_path("online_ckpt.h5");
  {
    auto env_b = make_env("Acrobot-v1");
    OnlineDqn first(*env_b, s);
    first.run(1050);  // mid-episode (Acrobot episodes of a random policy last 500 steps)
    first.save_checkpoint(path);
  }
  auto env_c = make_env("Acrobot-v1");
  auto second = OnlineDqn::resume(*env_c, s, path);
  EXPECT_EQ(second->steps(), 1050);
  second->run();
  EXPECT_EQ(second->steps(), whole.steps());
  EXPECT_EQ(second->episodes(), whole.episodes());
  EXPECT_TRUE(same_bits(whole.online_network().params(), second->online_network().params()));
  EXPECT_TRUE(same_bits(whole.target_network().params(), second->target_network().params()));
  EXPECT_TRUE(same_bits(whole.best_policy()->network().params(),
                        second->best_policy()->network().params()));
  ASSERT_EQ(second->evaluations().size(), whole.evaluations().size());
  // Another env or other settings are refused.
  auto cart = make_env("CartPole-v0");
  EXPECT_THROW(OnlineDqn::resume(*cart, s, path), Error);
  DqnSettings other = s;
  other.lr = 1e-2;
  EXPECT_THROW(OnlineDqn::resume(*env_c, other, path), Error);
  std::filesystem::remove(path);
}

TEST(QPolicy, SavedModelLoadsBitIdentically) {
  auto spec = env_spec("MountainCar-v0");
  nn::Network<float> net(q_architecture(2, 3, {8, 8}), 7);
  QPolicy p(net, box_normalizer(spec));
  const auto path = temp_path("q.h5");
  p.save(path, "{\"note\": 1}");
  auto q = QPolicy::load(path);
  EXPECT_TRUE(same_bits(p.network().params(), q->network().params()));
  ASSERT_TRUE(q->normalizer().has_value());
  EXPECT_EQ(q->normalizer()->mean, p.normalizer()->mean);
  EXPECT_EQ(q->normalizer()->std, p.normalizer()->std);
  RowMatrixF obs(2, 2), a, b;
  obs << -0.5f, 0.01f, 0.3f, -0.06f;
  p.action_scores(obs, a);
  q->action_scores(obs, b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(q->num_actions(), 3);
  std::filesystem::remove(path);
}

TEST(QPolicy, BadModelFilesGiveErrors) {
  EXPECT_THROW(QPolicy::load(temp_path("missing.h5")), Error);
  const auto garbage = temp_path("garbage.h5");
  write_text_atomically(garbage, "not hdf5");
  EXPECT_THROW(QPolicy::load(garbage), Error);
  // A valid model file that is not a Q-network (two parts).
  nn::Architecture arch = q_architecture(2, 3, {4});
  arch.parts.push_back(nn::mlp_part("extra", {4}, 2));
  const auto two = temp_path("two.h5");
  nn::save_model(two, nn::Network<float>(arch, 1));
  try {
    QPolicy::load(two);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a Q-network"), std::string::npos) << e.what();
  }
  std::filesystem::remove(garbage);
  std::filesystem::remove(two);
}

TEST(DqnSettings, TomlRoundTripAndBadKeys) {
  DqnSettings s;
  s.hidden = {64, 32};
  s.lr = 1e-3;
  s.prioritized = false;
  s.seed = 42;
  s.target_return = -110.0;
  const auto path = temp_path("s.toml");
  write_text_atomically(path, dqn_settings_to_toml(s));
  const DqnSettings t = load_dqn_settings_toml(path);
  EXPECT_EQ(to_json(t), to_json(s));
  write_text_atomically(path, "lr = 1e-3\nlearning_rate = 2\n");
  try {
    load_dqn_settings_toml(path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("learning_rate"), std::string::npos) << e.what();
  }
  write_text_atomically(path, "batch_size = -3\n");
  EXPECT_THROW(load_dqn_settings_toml(path), Error);
  write_text_atomically(path, "batch_size = 'x'\n");
  EXPECT_THROW(load_dqn_settings_toml(path), Error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace batchirl::rl
