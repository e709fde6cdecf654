#include "batchirl/env/sepsis_mdp.h"

#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <map>

#include "batchirl/core/error.h"

namespace batchirl::sepsis {
namespace {

// A branch of the enumeration: one way the draws can fall, and its probability.
struct Branch {
  Patient p;
  double prob;
};
using Branches = std::vector<Branch>;

// Replaces each branch by its children: split(p) gives (child, conditional probability) pairs.
template <typename Split>
Branches expand(const Branches& in, Split split) {
  Branches out;
  for (const Branch& b : in) {
    for (const auto& [child, prob] : split(b.p)) {
      if (prob > 0.0) out.push_back({child, b.prob * prob});
    }
  }
  return out;
}

using Children = std::vector<std::pair<Patient, double>>;

// With probability prob, change(p); else p unchanged.
template <typename Change>
Children maybe(const Patient& p, double prob, Change change) {
  Patient changed = p;
  change(changed);
  return {{changed, prob}, {p, 1.0 - prob}};
}

// One level down w.p. each_way, one up w.p. each_way, clamped to [0, top].
Children fluctuate(const Patient& p, int Patient::*level, int top, double each_way) {
  Patient down = p, up = p;
  down.*level = std::max(0, p.*level - 1);
  up.*level = std::min(top, p.*level + 1);
  return {{down, each_way}, {up, each_way}, {p, 1.0 - 2 * each_way}};
}

}  // namespace

std::vector<std::pair<int, double>> next_patient_distribution(const Patient& start, int action) {
  require(action >= 0 && action < kNumActions, "sepsis: action {} is out of range [0, {})", action,
          kNumActions);
  const int abx = action_abx(action), vent = action_vent(action), vaso = action_vaso(action);
  // Which vitals fluctuate depends only on the start flags and the action, as in the rules.
  const bool hr_sbp_frozen = abx == 1 || start.abx == 1;
  const bool o2_frozen = vent == 1 || start.vent == 1;
  const bool sbp_frozen_by_vaso = vaso == 1 || start.vaso == 1;
  const bool glucose_frozen = vaso == 1;

  Branches b = {{start, 1.0}};
  // Antibiotics.
  if (abx == 1) {
    b = expand(b, [](const Patient& p) {
      return p.hr == 2 ? maybe(p, 0.5, [](Patient& q) { q.hr = 1; }) : Children{{p, 1.0}};
    });
    b = expand(b, [](const Patient& p) {
      return p.sbp == 2 ? maybe(p, 0.5, [](Patient& q) { q.sbp = 1; }) : Children{{p, 1.0}};
    });
  } else if (start.abx == 1) {
    b = expand(b, [](const Patient& p) {
      return p.hr == 1 ? maybe(p, 0.1, [](Patient& q) { q.hr = 2; }) : Children{{p, 1.0}};
    });
    b = expand(b, [](const Patient& p) {
      return p.sbp == 1 ? maybe(p, 0.1, [](Patient& q) { q.sbp = 2; }) : Children{{p, 1.0}};
    });
  }
  // Ventilation.
  if (vent == 1) {
    b = expand(b, [](const Patient& p) {
      return p.o2 == 0 ? maybe(p, 0.7, [](Patient& q) { q.o2 = 1; }) : Children{{p, 1.0}};
    });
  } else if (start.vent == 1) {
    b = expand(b, [](const Patient& p) {
      return p.o2 == 1 ? maybe(p, 0.1, [](Patient& q) { q.o2 = 0; }) : Children{{p, 1.0}};
    });
  }
  // Vasopressors.
  if (vaso == 1) {
    b = expand(b, [](const Patient& p) -> Children {
      if (!p.diabetic) return maybe(p, 0.7, [](Patient& q) { q.sbp = std::min(2, q.sbp + 1); });
      if (p.sbp == 1) return maybe(p, 0.9, [](Patient& q) { q.sbp = 2; });
      if (p.sbp == 0) {
        Patient normal = p, high = p;
        normal.sbp = 1;
        high.sbp = 2;
        return {{normal, 0.5}, {high, 0.4}, {p, 0.1}};
      }
      return {{p, 1.0}};
    });
    b = expand(b, [](const Patient& p) {
      return p.diabetic ? maybe(p, 0.5, [](Patient& q) { q.glucose = std::min(4, q.glucose + 1); })
                        : Children{{p, 1.0}};
    });
  } else if (start.vaso == 1) {
    b = expand(b, [](const Patient& p) {
      return maybe(p, p.diabetic ? 0.05 : 0.1, [](Patient& q) { q.sbp = std::max(0, q.sbp - 1); });
    });
  }
  // Fluctuations of the vitals nothing froze.
  if (!hr_sbp_frozen) {
    b = expand(b, [](const Patient& p) { return fluctuate(p, &Patient::hr, 2, 0.1); });
  }
  if (!hr_sbp_frozen && !sbp_frozen_by_vaso) {
    b = expand(b, [](const Patient& p) { return fluctuate(p, &Patient::sbp, 2, 0.1); });
  }
  if (!o2_frozen) {
    b = expand(b, [](const Patient& p) { return fluctuate(p, &Patient::o2, 1, 0.1); });
  }
  if (!glucose_frozen) {
    b = expand(b, [](const Patient& p) {
      return fluctuate(p, &Patient::glucose, 4, p.diabetic ? 0.3 : 0.1);
    });
  }

  std::map<int, double> merged;
  for (Branch& br : b) {
    br.p.abx = abx;
    br.p.vent = vent;
    br.p.vaso = vaso;
    merged[full_index(br.p)] += br.prob;
  }
  return {merged.begin(), merged.end()};
}

PolicyTable deterministic_policy(std::span<const int> actions) {
  require(static_cast<int>(actions.size()) == kNumFullStates,
          "sepsis policy: {} actions, need one per full state ({})", actions.size(),
          kNumFullStates);
  PolicyTable t = PolicyTable::Zero(kNumFullStates, kNumActions);
  for (int s = 0; s < kNumFullStates; ++s) {
    require(actions[s] >= 0 && actions[s] < kNumActions,
            "sepsis policy: action {} of state {} is out of range [0, {})", actions[s], s,
            kNumActions);
    t(s, actions[s]) = 1.0;
  }
  return t;
}

PolicyTable uniform_policy() {
  return PolicyTable::Constant(kNumFullStates, kNumActions, 1.0 / kNumActions);
}

PolicyTable epsilon_soft_policy(std::span<const int> actions, double epsilon) {
  require(epsilon >= 0.0 && epsilon <= 1.0, "sepsis policy: epsilon must be in [0, 1], got {}",
          epsilon);
  PolicyTable t = deterministic_policy(actions);  // checks the actions
  t.setConstant(epsilon / (kNumActions - 1));
  for (int s = 0; s < kNumFullStates; ++s) t(s, actions[s]) = 1.0 - epsilon;
  return t;
}

PolicyTable lift_observation_policy(const RowMatrixD& obs_table) {
  require(obs_table.rows() == kNumObsStates && obs_table.cols() == kNumActions,
          "sepsis policy: observation table is {} x {}, need {} x {}", obs_table.rows(),
          obs_table.cols(), kNumObsStates, kNumActions);
  PolicyTable t(kNumFullStates, kNumActions);
  t.topRows(kNumObsStates) = obs_table;
  t.bottomRows(kNumObsStates) = obs_table;
  return t;
}

namespace {

void check_policy(const PolicyTable& policy) {
  require(policy.rows() == kNumFullStates && policy.cols() == kNumActions,
          "sepsis policy: table is {} x {}, need {} x {}", policy.rows(), policy.cols(),
          kNumFullStates, kNumActions);
  for (int s = 0; s < kNumFullStates; ++s) {
    const double sum = policy.row(s).sum();
    require(policy.row(s).minCoeff() >= 0.0 && std::abs(sum - 1.0) < 1e-6,
            "sepsis policy: row {} is not a distribution (sum {})", s, sum);
  }
}

// Σ_s' P(s'|s,a) v(s').
double expected_next(const SepsisMdp& mdp, int s, int a, std::span<const double> v) {
  double total = 0.0;
  for (const Outcome& o : mdp.outcomes(s, a)) total += o.prob * v[o.next];
  return total;
}

void check_gamma(double gamma, bool allow_one, const char* who) {
  require(gamma >= 0.0 && (allow_one ? gamma <= 1.0 : gamma < 1.0),
          "{}: gamma must be in [0, {}), got {}", who, allow_one ? "1]" : "1", gamma);
}

}  // namespace

SepsisMdp::SepsisMdp() {
  begin_.reserve(kNumMdpStates * kNumActions + 1);
  begin_.push_back(0);
  reward_.assign(kNumMdpStates * kNumActions, 0.0);
  for (int s = 0; s < kNumFullStates; ++s) {
    const Patient p = patient_from_full_index(s);
    for (int a = 0; a < kNumActions; ++a) {
      double death = 0.0, discharge = 0.0;
      for (const auto& [next, prob] : next_patient_distribution(p, a)) {
        const double r = reward(patient_from_full_index(next));
        if (r < 0) {
          death += prob;
        } else if (r > 0) {
          discharge += prob;
        } else {
          outcomes_.push_back({next, prob});
        }
      }
      if (death > 0.0) outcomes_.push_back({kDeath, death});
      if (discharge > 0.0) outcomes_.push_back({kDischarge, discharge});
      reward_[index(s, a)] = discharge - death;
      begin_.push_back(static_cast<int>(outcomes_.size()));
    }
  }
  for (int s : {kDeath, kDischarge}) {
    for (int a = 0; a < kNumActions; ++a) {
      outcomes_.push_back({s, 1.0});
      begin_.push_back(static_cast<int>(outcomes_.size()));
    }
  }

  // Start distribution: the prior over non-terminal full states, renormalised.
  initial_.assign(kNumMdpStates, 0.0);
  double total = 0.0;
  for (int s = 0; s < kNumFullStates; ++s) {
    const Patient p = patient_from_full_index(s);
    if (p.abx || p.vaso || p.vent || is_terminal(p)) continue;
    const auto& glucose = p.diabetic ? kGlucosePriorDiabetic : kGlucosePrior;
    const double prior = (p.diabetic ? kPDiabetes : 1.0 - kPDiabetes) * kHrPrior[p.hr] *
                         kSbpPrior[p.sbp] * kO2Prior[p.o2] * glucose[p.glucose];
    initial_[s] = prior;
    total += prior;
  }
  for (double& x : initial_) x /= total;
}

std::span<const Outcome> SepsisMdp::outcomes(int s, int a) const {
  require(s >= 0 && s < kNumMdpStates && a >= 0 && a < kNumActions,
          "sepsis MDP: (state {}, action {}) is out of range", s, a);
  const int i = index(s, a);
  return {outcomes_.data() + begin_[i], static_cast<std::size_t>(begin_[i + 1] - begin_[i])};
}

double SepsisMdp::transition(int s, int a, int next) const {
  for (const Outcome& o : outcomes(s, a)) {
    if (o.next == next) return o.prob;
  }
  return 0.0;
}

std::vector<double> evaluate_discounted(const SepsisMdp& mdp, const PolicyTable& policy,
                                        double gamma) {
  check_policy(policy);
  check_gamma(gamma, false, "evaluate_discounted");
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(kNumMdpStates);
  for (int s = 0; s < kNumMdpStates; ++s) {
    entries.emplace_back(s, s, 1.0);
    if (s >= kNumFullStates) continue;  // absorbing: V = 0
    for (int a = 0; a < kNumActions; ++a) {
      const double pa = policy(s, a);
      if (pa == 0.0) continue;
      rhs[s] += pa * mdp.expected_reward(s, a);
      for (const Outcome& o : mdp.outcomes(s, a)) {
        if (o.next < kNumFullStates) entries.emplace_back(s, o.next, -gamma * pa * o.prob);
      }
    }
  }
  Eigen::SparseMatrix<double> m(kNumMdpStates, kNumMdpStates);
  m.setFromTriplets(entries.begin(), entries.end());  // sums duplicates
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(m);
  require(lu.info() == Eigen::Success, "evaluate_discounted: the linear system is singular");
  const Eigen::VectorXd v = lu.solve(rhs);
  return {v.data(), v.data() + v.size()};
}

std::vector<double> evaluate_discounted_iterative(const SepsisMdp& mdp, const PolicyTable& policy,
                                                  double gamma, double tolerance) {
  check_policy(policy);
  check_gamma(gamma, false, "evaluate_discounted_iterative");
  std::vector<double> v(kNumMdpStates, 0.0), next(kNumMdpStates, 0.0);
  while (true) {
    double moved = 0.0;
    for (int s = 0; s < kNumFullStates; ++s) {
      double total = 0.0;
      for (int a = 0; a < kNumActions; ++a) {
        if (policy(s, a) == 0.0) continue;
        total += policy(s, a) * (mdp.expected_reward(s, a) + gamma * expected_next(mdp, s, a, v));
      }
      next[s] = total;
      moved = std::max(moved, std::abs(total - v[s]));
    }
    v.swap(next);
    if (moved <= tolerance) return v;
  }
}

std::vector<double> finite_horizon_values(const SepsisMdp& mdp, const PolicyTable& policy,
                                          double gamma, int horizon) {
  check_policy(policy);
  check_gamma(gamma, true, "finite_horizon_values");
  require(horizon >= 0, "finite_horizon_values: horizon must be >= 0, got {}", horizon);
  // v holds V_k: the expected return of the k steps still to go; V_0 = 0.
  std::vector<double> v(kNumMdpStates, 0.0), next(kNumMdpStates, 0.0);
  for (int k = 1; k <= horizon; ++k) {
    for (int s = 0; s < kNumFullStates; ++s) {
      double total = 0.0;
      for (int a = 0; a < kNumActions; ++a) {
        if (policy(s, a) == 0.0) continue;
        total += policy(s, a) * (mdp.expected_reward(s, a) + gamma * expected_next(mdp, s, a, v));
      }
      next[s] = total;
    }
    v.swap(next);
  }
  return v;
}

double expected_start_value(const SepsisMdp& mdp, std::span<const double> values) {
  double total = 0.0;
  for (int s = 0; s < kNumMdpStates; ++s) total += mdp.initial()[s] * values[s];
  return total;
}

double episode_value(const SepsisMdp& mdp, const PolicyTable& policy, double gamma, int horizon) {
  return expected_start_value(mdp, finite_horizon_values(mdp, policy, gamma, horizon));
}

PolicyIterationResult policy_iteration(const SepsisMdp& mdp,
                                       const PolicyIterationSettings& settings) {
  check_gamma(settings.gamma, false, "policy_iteration");
  PolicyIterationResult result;
  result.policy.assign(kNumFullStates, 0);
  for (int it = 0; it < settings.max_iterations; ++it) {
    result.value = evaluate_discounted(mdp, deterministic_policy(result.policy), settings.gamma);
    bool changed = false;
    for (int s = 0; s < kNumFullStates; ++s) {
      auto q = [&](int a) {
        return mdp.expected_reward(s, a) + settings.gamma * expected_next(mdp, s, a, result.value);
      };
      int best = result.policy[s];
      double best_q = q(best);
      for (int a = 0; a < kNumActions; ++a) {
        const double qa = q(a);
        if (qa > best_q + settings.improvement_tolerance) {
          best = a;
          best_q = qa;
        }
      }
      if (best != result.policy[s]) {
        result.policy[s] = best;
        changed = true;
      }
    }
    if (!changed) {
      result.iterations = it;
      return result;
    }
  }
  fail("policy_iteration: not converged after {} iterations", settings.max_iterations);
}

ValueIterationResult value_iteration(const SepsisMdp& mdp, const RowMatrixD& reward,
                                     const ValueIterationSettings& settings) {
  check_gamma(settings.gamma, false, "value_iteration");
  require(reward.rows() == kNumObsStates && reward.cols() == kNumActions,
          "value_iteration: reward table is {} x {}, need {} x {}", reward.rows(), reward.cols(),
          kNumObsStates, kNumActions);
  ValueIterationResult result;
  std::vector<double> v(kNumMdpStates, 0.0), next(kNumMdpStates, 0.0);
  auto q = [&](int s, int a) {
    return reward(s % kNumObsStates, a) + settings.gamma * expected_next(mdp, s, a, v);
  };
  for (int it = 1; it <= settings.max_iterations; ++it) {
    double moved = 0.0;
    for (int s = 0; s < kNumFullStates; ++s) {
      double best = q(s, 0);
      for (int a = 1; a < kNumActions; ++a) best = std::max(best, q(s, a));
      next[s] = best;
      moved = std::max(moved, std::abs(best - v[s]));
    }
    v.swap(next);
    if (moved <= settings.tolerance) {
      result.iterations = it;
      result.policy.resize(kNumFullStates);
      for (int s = 0; s < kNumFullStates; ++s) {
        int best = 0;
        for (int a = 1; a < kNumActions; ++a) {
          if (q(s, a) > q(s, best)) best = a;
        }
        result.policy[s] = best;
      }
      result.value = std::move(v);
      return result;
    }
  }
  fail("value_iteration: not converged after {} iterations (tolerance {})", settings.max_iterations,
       settings.tolerance);
}

}  // namespace batchirl::sepsis
