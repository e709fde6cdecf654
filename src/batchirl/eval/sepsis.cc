#include "batchirl/eval/sepsis.h"

#include <cmath>
#include <span>

#include "batchirl/core/error.h"
#include "batchirl/eval/evaluate.h"

namespace batchirl {

SepsisStatePolicy::SepsisStatePolicy(sepsis::PolicyTable table, std::string name)
    : table_(std::move(table)), name_(std::move(name)) {
  require(table_.rows() == sepsis::kNumFullStates && table_.cols() == sepsis::kNumActions,
          "{}: policy table is {} x {}, need {} x {}", name_, table_.rows(), table_.cols(),
          sepsis::kNumFullStates, sepsis::kNumActions);
}

void SepsisStatePolicy::probabilities(const RowMatrixF& states, RowMatrixF& probs) const {
  require(states.cols() == sepsis::kStateDim, "{}: rows have {} values, need the {} of a state",
          name_, states.cols(), sepsis::kStateDim);
  probs.resize(states.rows(), sepsis::kNumActions);
  for (Eigen::Index i = 0; i < states.rows(); ++i) {
    int level[sepsis::kStateDim];
    for (int j = 0; j < sepsis::kStateDim; ++j) {
      const float v = states(i, j);
      require(v == std::floor(v) && v >= 0 && v < sepsis::kLevels[j],
              "{}: row {} value {} = {} is not a level of Sepsis-Sim-v2's state", name_, i, j, v);
      level[j] = static_cast<int>(v);
    }
    const sepsis::Patient p{level[0], level[1], level[2], level[3],
                            level[4], level[5], level[6], level[7]};
    probs.row(i) = table_.row(sepsis::full_index(p)).cast<float>();
  }
}

SepsisReferences sepsis_references(const sepsis::SepsisMdp& mdp,
                                   const SepsisClinicianSettings& settings) {
  SepsisReferences r;
  r.optimum = sepsis::policy_iteration(mdp, settings.solver);
  r.optimal = sepsis::deterministic_policy(r.optimum.policy);
  r.clinician = sepsis::epsilon_soft_policy(r.optimum.policy, settings.epsilon);
  return r;
}

std::shared_ptr<SepsisStatePolicy> make_sepsis_clinician(const SepsisClinicianSettings& settings) {
  const sepsis::SepsisMdp mdp;
  return std::make_shared<SepsisStatePolicy>(sepsis_references(mdp, settings).clinician,
                                             "clinician");
}

RowMatrixF sepsis_observation_rows() {
  RowMatrixF obs(sepsis::kNumObsStates, sepsis::kObsDim);
  for (int o = 0; o < sepsis::kNumObsStates; ++o) {
    const sepsis::Patient p = sepsis::patient_from_obs_index(o);
    const int v[sepsis::kObsDim] = {p.hr, p.sbp, p.o2, p.glucose, p.abx, p.vaso, p.vent};
    for (int j = 0; j < sepsis::kObsDim; ++j) obs(o, j) = static_cast<float>(v[j]);
  }
  return obs;
}

sepsis::PolicyTable sepsis_observation_table(const Policy& policy, bool greedy) {
  require(
      policy.action_space().is_discrete() && policy.obs_dim() == sepsis::kObsDim &&
          policy.num_actions() == sepsis::kNumActions,
      "sepsis: policy '{}' ({} obs, {} actions) does not fit Sepsis-Sim-v2 ({} obs, {} actions)",
      policy.name(), policy.obs_dim(), policy.num_actions(), sepsis::kObsDim, sepsis::kNumActions);
  const RowMatrixF obs = sepsis_observation_rows();
  RowMatrixF probs;
  policy.probabilities(obs, probs);
  RowMatrixD table = RowMatrixD::Zero(sepsis::kNumObsStates, sepsis::kNumActions);
  for (int o = 0; o < sepsis::kNumObsStates; ++o) {
    std::span<const float> row(probs.data() + o * probs.cols(), sepsis::kNumActions);
    if (greedy) {
      table(o, argmax(row)) = 1.0;
    } else {
      table.row(o) = probs.row(o).cast<double>();
      table.row(o) /= table.row(o).sum();
    }
  }
  return sepsis::lift_observation_policy(table);
}

double sepsis_true_value(const sepsis::SepsisMdp& mdp, const Policy& policy, double gamma) {
  // The per-episode mixture of rl/rollout.h: the episode's value is its component's.
  if (const auto* mixture = dynamic_cast<const MixturePolicy*>(&policy)) {
    double total = 0.0;
    for (std::size_t j = 0; j < mixture->components().size(); ++j) {
      total += mixture->weights()[j] *
               sepsis::episode_value(mdp, sepsis_observation_table(*mixture->components()[j], true),
                                     gamma);
    }
    return total;
  }
  return sepsis::episode_value(mdp, sepsis_observation_table(policy, !is_uniform_random(policy)),
                               gamma);
}

nlohmann::json sepsis_true_values_json(const Policy& policy) {
  const sepsis::SepsisMdp mdp;
  const SepsisReferences refs = sepsis_references(mdp);
  nlohmann::json out;
  out["true_value_horizon"] = sepsis::kHorizon;
  for (const auto& [gamma, suffix] : {std::pair{0.99, "gamma_0.99"}, std::pair{1.0, "gamma_1"}}) {
    const std::string key = std::string("true_value_") + suffix;
    out[key] = sepsis_true_value(mdp, policy, gamma);
    out["clinician_" + key] = sepsis::episode_value(mdp, refs.clinician, gamma);
    out["optimal_" + key] = sepsis::episode_value(mdp, refs.optimal, gamma);
    out["random_" + key] = sepsis::episode_value(mdp, sepsis::uniform_policy(), gamma);
  }
  return out;
}

RowMatrixD sepsis_reward_table(const FeatureMap& phi, const Eigen::VectorXd& w) {
  require(
      phi.obs_dim() == sepsis::kObsDim && phi.num_actions() == sepsis::kNumActions,
      "sepsis: features '{}' ({} obs, {} actions) do not fit Sepsis-Sim-v2 ({} obs, {} actions)",
      phi.name(), phi.obs_dim(), phi.num_actions(), sepsis::kObsDim, sepsis::kNumActions);
  require(w.size() == phi.dim(), "sepsis: reward weights have {} entries, features '{}' have {}",
          w.size(), phi.name(), phi.dim());
  const RowMatrixF obs = sepsis_observation_rows();
  RowMatrixD reward(sepsis::kNumObsStates, sepsis::kNumActions);
  std::vector<int32_t> actions(sepsis::kNumObsStates);
  RowMatrixD f;
  for (int a = 0; a < sepsis::kNumActions; ++a) {
    std::fill(actions.begin(), actions.end(), a);
    phi.features(obs, actions, f);
    reward.col(a) = f * w;
  }
  return reward;
}

SepsisOutcomes sepsis_outcomes(const sepsis::SepsisMdp& mdp, const sepsis::PolicyTable& policy,
                               int horizon) {
  std::vector<double> mass = mdp.initial(), next(sepsis::kNumMdpStates);
  for (int t = 0; t < horizon; ++t) {
    std::fill(next.begin(), next.end(), 0.0);
    next[sepsis::kDeath] = mass[sepsis::kDeath];
    next[sepsis::kDischarge] = mass[sepsis::kDischarge];
    for (int s = 0; s < sepsis::kNumFullStates; ++s) {
      if (mass[s] == 0) continue;
      for (int a = 0; a < sepsis::kNumActions; ++a) {
        const double p = mass[s] * policy(s, a);
        if (p == 0) continue;
        for (const sepsis::Outcome& o : mdp.outcomes(s, a)) next[o.next] += p * o.prob;
      }
    }
    mass.swap(next);
  }
  return {mass[sepsis::kDeath], mass[sepsis::kDischarge]};
}

nlohmann::json sepsis_transfer_values_json(const sepsis::SepsisMdp& mdp, const RowMatrixD& reward,
                                           double gamma) {
  RowMatrixD scaled = reward;
  const double max_abs = reward.cwiseAbs().maxCoeff();
  if (max_abs > 0) scaled /= max_abs;
  sepsis::ValueIterationSettings vs;
  vs.gamma = gamma;
  const sepsis::ValueIterationResult vi = sepsis::value_iteration(mdp, scaled, vs);
  const sepsis::PolicyTable greedy = sepsis::deterministic_policy(vi.policy);
  const SepsisOutcomes outcomes = sepsis_outcomes(mdp, greedy);
  return {{"transfer_value_gamma_0.99", sepsis::episode_value(mdp, greedy, 0.99)},
          {"transfer_value_gamma_1", sepsis::episode_value(mdp, greedy, 1.0)},
          {"transfer_death", outcomes.death},
          {"transfer_discharge", outcomes.discharge},
          {"transfer_vi_iterations", vi.iterations},
          {"transfer_vi_gamma", gamma}};
}

}  // namespace batchirl
