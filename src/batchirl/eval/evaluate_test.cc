#include "batchirl/eval/evaluate.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/eval/collect.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl {
namespace {

using test_util::ConstantPolicy;
using test_util::LeanCartPolePolicy;
using test_util::RecordingPolicy;

EvalSettings settings(int episodes, uint64_t seed) {
  EvalSettings s;
  s.episodes = episodes;
  s.seed = seed;
  return s;
}

// rollout_returns with explicit settings, to compare evaluate() against.
ReturnStats direct(Env& env, const Policy& policy, int episodes, uint64_t seed, bool stochastic) {
  RolloutSettings r;
  r.episodes = episodes;
  r.seed = seed;
  r.stochastic = stochastic;
  return rollout_returns(env, policy, r);
}

TEST(EvaluateTest, ExpertAndRandomStartWhereThePolicyStarts) {
  auto env = make_env("CartPole-v0");
  // A policy that falls quickly and an expert that balances: different lengths, so the start rows
  // are only right if each rollout restarted from reset(seed + k).
  const ConstantPolicy push_left(4, 2, 0);
  const LeanCartPolePolicy lean;
  RecordingPolicy policy(push_left), expert(lean);
  const EvalResult r = evaluate(*env, policy, &expert, nullptr, settings(6, 321));
  ASSERT_TRUE(r.expert.has_value());
  const auto policy_starts = policy.starts(r.policy.lengths);
  const auto expert_starts = expert.starts(r.expert->lengths);
  ASSERT_EQ(policy_starts.size(), 6u);
  for (int k = 0; k < 6; ++k) {
    env->reset(321 + k);
    const auto o = env->observation();
    const std::vector<float> start(o.begin(), o.end());
    EXPECT_EQ(policy_starts[k], start) << k;
    EXPECT_EQ(expert_starts[k], start) << k;
  }
  // The random reference: the uniform policy sampled on the same starts with the same seed.
  EXPECT_EQ(r.random.returns, direct(*env, RandomPolicy(4, 2), 6, 321, true).returns);
  EXPECT_EQ(r.expert->returns, direct(*env, lean, 6, 321, false).returns);
  EXPECT_EQ(r.policy.returns, direct(*env, push_left, 6, 321, false).returns);
}

TEST(EvaluateTest, UniformRandomPolicySamplesEveryOtherPolicyIsGreedy) {
  auto env = make_env("CartPole-v0");
  const RandomPolicy random(4, 2);
  EXPECT_TRUE(is_uniform_random(random));
  EXPECT_FALSE(is_uniform_random(LeanCartPolePolicy()));
  const EvalSettings s = settings(20, 5);
  EXPECT_TRUE(eval_rollout_settings(random, s).stochastic);
  EXPECT_FALSE(eval_rollout_settings(LeanCartPolePolicy(), s).stochastic);

  // The random policy as the evaluated policy: sampled, exactly as the random reference; greedy
  // on its uniform π would be "always action 0".
  const EvalResult r = evaluate(*env, random, nullptr, nullptr, s);
  EXPECT_EQ(r.policy.returns, r.random.returns);
  EXPECT_EQ(r.policy.returns, direct(*env, random, 20, 5, true).returns);
  const ReturnStats always_left = direct(*env, ConstantPolicy(4, 2, 0), 20, 5, false);
  EXPECT_EQ(direct(*env, random, 20, 5, false).returns, always_left.returns);
  EXPECT_NE(r.policy.returns, always_left.returns);
  EXPECT_GT(r.random.mean, always_left.mean);

  // A one-hot policy that pushes right is greedy whatever the rule: same as a direct rollout.
  const ConstantPolicy right(4, 2, 1);
  EXPECT_EQ(evaluate(*env, right, nullptr, nullptr, s).policy.returns,
            direct(*env, right, 20, 5, false).returns);
}

TEST(EvaluateTest, MixtureActsGreedilyWithOneComponentPerEpisode) {
  auto env = make_env("CartPole-v0");
  auto lean = std::make_shared<LeanCartPolePolicy>();
  auto left = std::make_shared<ConstantPolicy>(4, 2, 0);
  const MixturePolicy mix({lean, left}, {0.5, 0.5});
  EXPECT_FALSE(is_uniform_random(mix));
  const EvalResult r = evaluate(*env, mix, nullptr, nullptr, settings(30, 8));
  EXPECT_EQ(r.policy.returns, direct(*env, mix, 30, 8, false).returns);
  int full = 0;
  for (double x : r.policy.returns) full += x == 200.0;
  EXPECT_GT(full, 5);
  EXPECT_LT(full, 25);
}

TEST(EvaluateTest, NormalisesByExpertAndRandom) {
  auto env = make_env("CartPole-v0");
  const LeanCartPolePolicy lean;
  const ConstantPolicy left(4, 2, 0);
  const EvalSettings s = settings(10, 77);
  const EvalResult r = evaluate(*env, left, &lean, nullptr, s);
  const double policy = direct(*env, left, 10, 77, false).mean;
  const double random = direct(*env, RandomPolicy(4, 2), 10, 77, true).mean;
  EXPECT_DOUBLE_EQ(r.expert->mean, 200.0);
  EXPECT_DOUBLE_EQ(r.random.mean, random);
  ASSERT_TRUE(r.normalized_return.has_value());
  EXPECT_DOUBLE_EQ(*r.normalized_return, (policy - random) / (200.0 - random));
  EXPECT_LT(*r.normalized_return, 0.0);  // always-left is worse than random on CartPole
  EXPECT_DOUBLE_EQ(*evaluate(*env, lean, &lean, nullptr, s).normalized_return, 1.0);

  // An "expert" that does not beat random: its return is reported, no normalised return.
  const EvalResult weak = evaluate(*env, lean, &left, nullptr, s);
  ASSERT_TRUE(weak.expert.has_value());
  EXPECT_LT(weak.expert->mean, weak.random.mean);
  EXPECT_FALSE(weak.normalized_return.has_value());
  // No expert at all: neither.
  const EvalResult none = evaluate(*env, lean, nullptr, nullptr, s);
  EXPECT_FALSE(none.expert.has_value());
  EXPECT_FALSE(none.normalized_return.has_value());
}

TEST(EvaluateTest, TopKOnTheGivenEpisodes) {
  auto env = make_env("CartPole-v0");
  const LeanCartPolePolicy lean;
  RolloutSettings record;
  record.episodes = 3;
  record.seed = 1000;
  const Dataset heldout = collect_episodes(*env, lean, record);
  const RandomPolicy random(4, 2);
  const EvalResult r = evaluate(*env, random, nullptr, &heldout, settings(3, 0));
  ASSERT_EQ(r.top_k.size(), 2u);
  EXPECT_EQ(r.top_k[0].k, 1);
  EXPECT_EQ(r.top_k[1].k, 3);
  // Uniform scores: ties get fractional credit, so top-1 is 1/2 on 2 actions whatever the data;
  // top-3 of 2 actions cannot tell policies apart: no value.
  ASSERT_TRUE(r.top(1).has_value());
  EXPECT_EQ(*r.top(1), 0.5);
  EXPECT_FALSE(r.top(3).has_value());
  EXPECT_FALSE(r.top(2).has_value());  // not requested
  EXPECT_DOUBLE_EQ(*evaluate(*env, lean, nullptr, &heldout, settings(1, 0)).top(1), 1.0);

  // Other data gives other numbers: the match is on the episodes given, not on some fixed set.
  const ConstantPolicy right(4, 2, 1);
  const Dataset all_right = collect_episodes(*env, right, record);
  const double lean_on_right = *evaluate(*env, lean, nullptr, &all_right, settings(1, 0)).top(1);
  EXPECT_DOUBLE_EQ(lean_on_right, top_k_match(lean, all_right, 1).value());
  EXPECT_LT(lean_on_right, 1.0);
  EXPECT_DOUBLE_EQ(
      *evaluate(*env, ConstantPolicy(4, 2, 0), nullptr, &all_right, settings(1, 0)).top(1), 0.0);

  // Three actions (MountainCar): the uniform policy gets k/3 exactly, and top-3 has no value.
  auto car = make_env("MountainCar-v0");
  RolloutSettings one;
  one.episodes = 1;
  const Dataset car_data = collect_episodes(*car, ConstantPolicy(2, 3, 2), one);
  EvalSettings ks = settings(1, 0);
  ks.top_k = {1, 2, 3};
  const EvalResult car_random = evaluate(*car, RandomPolicy(2, 3), nullptr, &car_data, ks);
  EXPECT_EQ(car_random.top(1), 1.0 / 3.0);
  EXPECT_EQ(car_random.top(2), 2.0 / 3.0);
  EXPECT_FALSE(car_random.top(3).has_value());

  // Which k to report; without held-out episodes the requested k have no value.
  EvalSettings s = settings(1, 0);
  s.top_k = {2};
  const EvalResult two = evaluate(*env, lean, nullptr, nullptr, s);
  ASSERT_EQ(two.top_k.size(), 1u);
  EXPECT_EQ(two.top_k[0].k, 2);
  EXPECT_FALSE(two.top(2).has_value());
}

TEST(EvaluateTest, JsonHasTheKeysEvalAndTheGridWrite) {
  auto env = make_env("CartPole-v0");
  const LeanCartPolePolicy lean;
  RolloutSettings record;
  record.episodes = 2;
  const Dataset heldout = collect_episodes(*env, lean, record);
  const RandomPolicy random(4, 2);
  const EvalResult r = evaluate(*env, random, &lean, &heldout, settings(4, 9));
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j.size(), 12u) << j.dump();
  EXPECT_EQ(j["mean_return"], r.policy.mean);
  EXPECT_EQ(j["std_return"], r.policy.std);
  EXPECT_EQ(j["expert_return"], 200.0);
  EXPECT_EQ(j["random_return"], r.random.mean);
  EXPECT_EQ(j["normalized_return"], 0.0);
  EXPECT_EQ(j["test_top1"], 0.5);    // held-out episodes are the test set unless told otherwise
  EXPECT_FALSE(j.contains("top1"));  // only the labelled key
  EXPECT_TRUE(j["test_top3"].is_null());  // k ≥ |A|: null, not 1
  // No gamma: no discounted figures, and null rather than absent.
  for (const char* key : {"gamma", "discounted_return", "expert_discounted_return",
                          "random_discounted_return", "value_error"}) {
    EXPECT_TRUE(j.at(key).is_null()) << key;
  }
  // The held-out set names the keys.
  EvalSettings on_validation = settings(4, 9);
  on_validation.heldout_set = "validation";
  const nlohmann::json v = to_json(evaluate(*env, random, &lean, &heldout, on_validation));
  EXPECT_EQ(v["validation_top1"], 0.5);
  EXPECT_FALSE(v.contains("test_top1"));
  // Missing values are null, not absent.
  EvalSettings discounted = settings(4, 9);
  discounted.gamma = 0.9;
  const nlohmann::json none = to_json(evaluate(*env, random, nullptr, nullptr, discounted));
  EXPECT_EQ(none.size(), 12u) << none.dump();
  for (const char* key : {"expert_return", "normalized_return", "test_top1", "test_top3",
                          "expert_discounted_return", "value_error"}) {
    EXPECT_TRUE(none.at(key).is_null()) << key;
  }
  EXPECT_EQ(none["gamma"], 0.9);
  EXPECT_TRUE(none["discounted_return"].is_number());
  EXPECT_TRUE(none["random_discounted_return"].is_number());
}

// Three steps per episode; action a earns reward 1 + a, the start state is irrelevant.
class ThreeStepEnv final : public Env {
 public:
  ThreeStepEnv() {
    spec_.id = "ThreeStep-v0";
    spec_.obs_dim = 1;
    spec_.state_dim = 1;
    spec_.max_episode_steps = 3;
    spec_.obs_low = {0.0f};
    spec_.obs_high = {3.0f};
    spec_.set_action_space(ActionSpace::discrete(2));
  }
  const EnvSpec& spec() const override { return spec_; }
  void reset(uint64_t) override { reset(); }
  void reset(const SeedSequence&) override { reset(); }
  void reset() override { set_elapsed(0); }
  using Env::step;
  StepResult step(ActionView action) override {
    set_elapsed(elapsed_ + 1);
    return StepResult{1.0 + action.index(), false, elapsed_ >= 3};
  }
  std::span<const float> observation() const override { return {&obs_, 1}; }
  std::span<const double> state() const override { return {&state_, 1}; }
  void set_state(std::span<const double> state, int elapsed_steps = 0) override {
    require(state.size() == 1, "ThreeStep-v0: set_state needs 1 value");
    set_elapsed(elapsed_steps);
  }
  int elapsed_steps() const override { return elapsed_; }

 private:
  void set_elapsed(int t) {
    elapsed_ = t;
    state_ = t;
    obs_ = static_cast<float>(t);
  }
  EnvSpec spec_;
  int elapsed_ = 0;
  double state_ = 0;
  float obs_ = 0;
};

TEST(EvaluateTest, DiscountedReturnsAndValueErrorAreExact) {
  ThreeStepEnv env;
  const ConstantPolicy low(1, 2, 0), high(1, 2, 1);  // rewards 1, 1, 1 and 2, 2, 2
  EvalSettings s = settings(5, 0);
  s.gamma = 0.5;
  const EvalResult r = evaluate(env, low, &high, nullptr, s);
  ASSERT_TRUE(r.discounted.has_value());
  ASSERT_TRUE(r.discounted->expert.has_value());
  EXPECT_EQ(r.discounted->gamma, 0.5);
  EXPECT_EQ(r.discounted->policy.returns, std::vector<double>(5, 1.75));  // 1 + 0.5 + 0.25
  EXPECT_EQ(r.discounted->expert->returns, std::vector<double>(5, 3.5));
  EXPECT_EQ(r.discounted->policy.mean, 1.75);
  EXPECT_EQ(r.discounted->expert->mean, 3.5);
  EXPECT_EQ(r.policy.mean, 3.0);  // the undiscounted return is unchanged
  ASSERT_TRUE(r.value_error.has_value());
  EXPECT_EQ(*r.value_error, 1.75);  // |3.5 − 1.75|, the expert above the policy
  // Random: every step's reward is 1 or 2, so each discounted return is 1.75 + 0.25·(bits).
  for (std::size_t k = 0; k < r.random.returns.size(); ++k) {
    const double d = r.discounted->random.returns[k];
    EXPECT_GE(d, 1.75);
    EXPECT_LE(d, 3.5);
  }
  // |·|: the same value error when the policy beats the "expert".
  EXPECT_EQ(evaluate(env, high, &low, nullptr, s).value_error, 1.75);
  // γ = 1 is the undiscounted return; γ = 0 the first reward.
  s.gamma = 1.0;
  const EvalResult one = evaluate(env, high, &low, nullptr, s);
  EXPECT_EQ(one.discounted->policy.returns, one.policy.returns);
  EXPECT_EQ(one.value_error, 3.0);
  s.gamma = 0.0;
  EXPECT_EQ(evaluate(env, high, &low, nullptr, s).discounted->policy.mean, 2.0);
  // JSON: the three figures the thesis compares.
  s.gamma = 0.5;
  const nlohmann::json j = to_json(evaluate(env, low, &high, nullptr, s));
  EXPECT_EQ(j["gamma"], 0.5);
  EXPECT_EQ(j["discounted_return"], 1.75);
  EXPECT_EQ(j["expert_discounted_return"], 3.5);
  EXPECT_EQ(j["value_error"], 1.75);
  // Without an expert: discounted returns, but no value error.
  const EvalResult alone = evaluate(env, low, nullptr, nullptr, s);
  EXPECT_TRUE(alone.discounted.has_value());
  EXPECT_FALSE(alone.value_error.has_value());
  s.gamma = 1.5;
  EXPECT_THROW(evaluate(env, low, &high, nullptr, s), Error);
}

// Runs f, expecting a batchirl::Error whose message is one line containing `part`.
template <typename F>
void expect_error(F f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one containing '" << part << "'";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(part), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(EvaluateTest, RejectsWhatDoesNotFit) {
  auto cart = make_env("CartPole-v0");
  auto car = make_env("MountainCar-v0");
  const LeanCartPolePolicy lean;
  const RandomPolicy car_random(2, 3);
  expect_error([&] { evaluate(*car, lean, nullptr, nullptr, settings(1, 0)); },
               "evaluate: the policy 'lean' (4 obs, 2 actions) does not fit MountainCar-v0 "
               "(2 obs, 3 actions)");
  expect_error([&] { evaluate(*car, car_random, &lean, nullptr, settings(1, 0)); },
               "evaluate: the expert 'lean' (4 obs, 2 actions) does not fit MountainCar-v0");
  RolloutSettings record;
  record.episodes = 1;
  const Dataset cart_data = collect_episodes(*cart, lean, record);
  expect_error([&] { evaluate(*car, car_random, nullptr, &cart_data, settings(1, 0)); },
               "evaluate: the held-out episodes (4 obs, 2 actions) do not fit MountainCar-v0");
  expect_error([&] { evaluate(*cart, lean, nullptr, nullptr, settings(0, 0)); },
               "evaluate: episodes must be positive, got 0");
  EvalSettings bad_k = settings(1, 0);
  bad_k.top_k = {1, 0};
  expect_error([&] { evaluate(*cart, lean, nullptr, nullptr, bad_k); },
               "evaluate: top-k: k must be at least 1, got 0");
}

}  // namespace
}  // namespace batchirl
