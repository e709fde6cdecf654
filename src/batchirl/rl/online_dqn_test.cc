#include "batchirl/rl/online_dqn.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/error.h"
#include "batchirl/rl/dqn_test_util.h"
#include "batchirl/rl/rollout.h"

namespace batchirl::rl {
namespace {

using test_util::same_bits;
using test_util::temp_path;

TEST(OnlineDqn, LearnsCartPole) {
  auto env = make_env("CartPole-v0");
  OnlineDqnSettings s;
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
  OnlineDqnSettings s;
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
  OnlineDqnSettings other = s;
  other.lr = 1e-2;
  EXPECT_THROW(OnlineDqn::resume(*env_c, other, path), Error);
  // A missing checkpoint is an Error naming it.
  try {
    OnlineDqn::resume(*env_c, s, temp_path("missing_ckpt.h5"));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing_ckpt"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(OnlineDqn, CheckpointsNeedAPath) {
  auto env = make_env("CartPole-v0");
  OnlineDqnSettings s;
  s.checkpoint_every = 100;
  EXPECT_THROW(OnlineDqn(*env, s), Error);
  s.buffer_capacity = 0;  // checked before anything is sized from it
  s.checkpoint_every = 0;
  EXPECT_THROW(OnlineDqn(*env, s), Error);
}

}  // namespace
}  // namespace batchirl::rl
