#include "batchirl/eval/sepsis.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/eval/collect.h"
#include "batchirl/rl/rollout.h"

namespace batchirl {
namespace {

using sepsis::Patient;

const sepsis::SepsisMdp& mdp() {
  static const sepsis::SepsisMdp m;
  return m;
}
const SepsisReferences& refs() {
  static const SepsisReferences r = sepsis_references(mdp());
  return r;
}

// An observation policy from a 720 × 8 table (what a learned policy is, seen from the MDP).
class ObsTablePolicy final : public Policy {
 public:
  explicit ObsTablePolicy(RowMatrixD table) : table_(std::move(table)) {}
  int num_actions() const override { return 8; }
  int obs_dim() const override { return 7; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    probs.resize(obs.rows(), 8);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const Patient p{int(obs(i, 0)), int(obs(i, 1)), int(obs(i, 2)), int(obs(i, 3)),
                      int(obs(i, 4)), int(obs(i, 5)), int(obs(i, 6)), 0};
      probs.row(i) = table_.row(sepsis::obs_index(p)).cast<float>();
    }
  }
  std::string name() const override { return "obs-table"; }

 private:
  RowMatrixD table_;
};

// The optimum's action for non-diabetics, used for everyone: a sensible observation policy.
RowMatrixD nondiabetic_optimum() {
  RowMatrixD t = RowMatrixD::Zero(sepsis::kNumObsStates, 8);
  for (int o = 0; o < sepsis::kNumObsStates; ++o) t(o, refs().optimum.policy[o]) = 1.0;
  return t;
}

TEST(SepsisEvalTest, ClinicianIsEpsilonSoftAroundTheOptimumOnTheFullState) {
  const auto clinician = make_sepsis_clinician();
  EXPECT_EQ(clinician->obs_dim(), 8);
  EXPECT_EQ(clinician->name(), "clinician");
  RowMatrixF states(2, 8);
  states << 2, 1, 0, 3, 0, 0, 0, 0,  //
      2, 1, 0, 3, 0, 0, 0, 1;        // the same vitals, diabetic
  RowMatrixF probs;
  clinician->probabilities(states, probs);
  for (int i = 0; i < 2; ++i) {
    const Patient p{2, 1, 0, 3, 0, 0, 0, i};
    const int best = refs().optimum.policy[sepsis::full_index(p)];
    EXPECT_FLOAT_EQ(probs(i, best), 0.95f);
    EXPECT_NEAR(probs.row(i).sum(), 1.0f, 1e-6);
  }
  states(0, 3) = 7;
  EXPECT_THROW(clinician->probabilities(states, probs), Error);
}

// The optimum is worth more than the clinician, which is worth more than random.
TEST(SepsisEvalTest, ReferenceValuesAreOrdered) {
  const nlohmann::json j = sepsis_true_values_json(RandomPolicy(7, 8));
  for (const char* g : {"gamma_0.99", "gamma_1"}) {
    const std::string k = std::string("true_value_") + g;
    EXPECT_GT(j["optimal_" + k].get<double>(), j["clinician_" + k].get<double>()) << g;
    EXPECT_GT(j["clinician_" + k].get<double>(), j["random_" + k].get<double>()) << g;
    // A uniform RandomPolicy samples, so its value is the uniform policy's.
    EXPECT_DOUBLE_EQ(j[k].get<double>(), j["random_" + k].get<double>()) << g;
  }
  EXPECT_EQ(j["true_value_horizon"], 20);
}

// The exact value of an observation policy against batchirl's own rollouts of it.
TEST(SepsisEvalTest, TrueValueMatchesRollouts) {
  const ObsTablePolicy policy(nondiabetic_optimum());
  auto env = make_env("Sepsis-Sim-v2");
  RolloutSettings rs;
  rs.episodes = 20000;
  rs.seed = 7;
  rs.gamma = 0.99;
  const ReturnStats r = rollout_returns(*env, policy, rs);
  const double se = r.std / std::sqrt(static_cast<double>(rs.episodes));
  EXPECT_NEAR(r.mean, sepsis_true_value(mdp(), policy, 1.0), 5 * se);
  const ReturnStats d = summarize_returns(r.discounted, r.lengths);
  EXPECT_NEAR(d.mean, sepsis_true_value(mdp(), policy, 0.99), 5 * se);
  // Blind to diabetes, it cannot beat the full-information optimum.
  EXPECT_LT(sepsis_true_value(mdp(), policy, 1.0),
            sepsis::episode_value(mdp(), refs().optimal, 1.0));
}

TEST(SepsisEvalTest, ObservationTablesActAsRolloutsDo) {
  // Greedy: the argmax, ties to the lowest action (uniform → action 0).
  const sepsis::PolicyTable greedy = sepsis_observation_table(RandomPolicy(7, 8), true);
  EXPECT_EQ(greedy(5, 0), 1.0);
  EXPECT_EQ(greedy(1000, 0), 1.0);
  const sepsis::PolicyTable sampled = sepsis_observation_table(RandomPolicy(7, 8), false);
  EXPECT_DOUBLE_EQ(sampled(5, 3), 1.0 / 8);
  // A mixture follows one component per episode: its value is the weighted one.
  auto a = std::make_shared<ObsTablePolicy>(nondiabetic_optimum());
  RowMatrixD zeros = RowMatrixD::Zero(sepsis::kNumObsStates, 8);
  zeros.col(0).setOnes();
  auto b = std::make_shared<ObsTablePolicy>(zeros);
  const MixturePolicy mix({a, b}, {0.25, 0.75});
  EXPECT_NEAR(sepsis_true_value(mdp(), mix, 1.0),
              0.25 * sepsis_true_value(mdp(), *a, 1.0) + 0.75 * sepsis_true_value(mdp(), *b, 1.0),
              1e-12);
  EXPECT_THROW(sepsis_observation_table(RandomPolicy(4, 2), true), Error);
}

// Recording on the state: the policy sees diabetes, the data does not.
TEST(SepsisEvalTest, CollectOnTheStateSeesDiabetes) {
  sepsis::PolicyTable t = sepsis::PolicyTable::Zero(sepsis::kNumFullStates, 8);
  t.topRows(sepsis::kNumObsStates).col(4).setOnes();     // non-diabetic: antibiotics
  t.bottomRows(sepsis::kNumObsStates).col(2).setOnes();  // diabetic: ventilation
  const SepsisStatePolicy by_diabetes(t, "by-diabetes");
  auto env = make_env("Sepsis-Sim-v2");
  RolloutSettings rs;
  rs.episodes = 200;
  rs.seed = 40;
  const Dataset d = collect_episodes(*env, by_diabetes, rs, PolicyInput::kState);
  EXPECT_EQ(d.obs_dim(), 7);
  EXPECT_EQ(d.env_id, "Sepsis-Sim-v2");
  int diabetic = 0;
  for (int k = 0; k < d.num_episodes(); ++k) {
    env->reset(rs.seed + k);
    const bool is_diabetic = env->state()[7] == 1.0;
    diabetic += is_diabetic;
    EXPECT_EQ(d.actions[d.episode_begin(k)], is_diabetic ? 2 : 4) << k;
    EXPECT_EQ(d.observations(d.episode_begin(k), 0), env->observation()[0]);
  }
  EXPECT_GT(diabetic, 10);
  // An observation-width policy does not fit the state.
  EXPECT_THROW(collect_episodes(*env, RandomPolicy(7, 8), rs, PolicyInput::kState), Error);
}

}  // namespace
}  // namespace batchirl
