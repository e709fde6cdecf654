// SCIRL, Structured Classification-based IRL (Klein et al. 2012; thesis §3.4.2): a structured
// large-margin classifier whose score is f_w(s,a) = wᵀμ^{π_E}(s,a), with μ^{π_E}(s,a_E) from
// LSTD-μ on the demonstrations (the expert's own next actions) and Klein's γ-heuristic
// μ(s,a≠a_E) = γ·μ(s,a_E) for the actions the data never shows. The reward is r(s,a) = wᵀφ(s,a).
//
// Classifier (Klein's StructuredClassifier): minimise
//   J(w) = mean_i [max_a (wᵀμ(s_i,a) + L(a_i,a)) − wᵀμ(s_i,a_i)] + (l2/2)‖w‖²,
// L = margin (1) for a ≠ a_i, 0 for a_i, by subgradient descent from w = 0 with the normalised
// subgradient and step 3/(t+1); the iterate with the lowest J is kept (a subgradient step is not a
// descent step; Klein kept the smallest subgradient norm, which need not be the best iterate).
// Decision rule at any state: argmax_a wᵀξᵀψ(s,a), i.e. μ(s,a) from the LSTD-μ model for every
// action — the heuristic needs a_E, which is unknown off the data.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/types.h"
#include "batchirl/data/dataset.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/irl/lstd_mu.h"
#include "batchirl/rl/policy.h"

namespace batchirl::irl {

// μ(s_i, a≠a_i) on the classifier's training samples.
enum class ScirlNonExpertMu {
  kHeuristic,  // γ·μ(s_i,a_i) (Klein; the thesis's SCIRL)
  kLstd,       // the LSTD-μ model's ξᵀψ(s_i,a), the same μ the decision rule uses
};
BATCHIRL_ENUM(ScirlNonExpertMu, {ScirlNonExpertMu::kHeuristic, "heuristic"},
              {ScirlNonExpertMu::kLstd, "lstd"})

struct ScirlSettings {
  LstdMuSettings lstd;  // γ (also the heuristic's factor), ridge ε = 0.01
  ScirlNonExpertMu non_expert_mu = ScirlNonExpertMu::kHeuristic;
  double margin = 1.0;   // L(a_i, a) for a ≠ a_i
  int iterations = 100;  // subgradient steps (Klein: 40 with a stop at ‖g‖ < 0.1; J is cheap)
  double step = 3.0;     // α_t = step / (t + 1), t = 1, 2, ... (Klein)
  double l2 = 0.0;  // (l2/2)‖w‖² (Klein: none; the reward's scale is irrelevant to the MDP)
  // The classifier trains on at most this many transitions, a uniform subsample without
  // replacement when the data is larger (it holds |A|·d values per sample; the objective is a
  // mean, so 10 000 samples estimate it well).
  int64_t max_samples = 10000;
  uint64_t seed = 0;  // the subsample
};

// Throws Error naming the field.
void validate(const ScirlSettings& s);
// lstd and seed are not read from a settings table: the run sets them (its LSTD-μ, its seed).
BATCHIRL_SETTINGS(ScirlSettings, non_expert_mu, margin, iterations, step, l2, max_samples)

// The decision rule argmax_a vᵀψ(s,a) (v = ξw), one-hot probabilities (ties to the lowest action);
// action_scores are the scores vᵀψ(s,a).
class LinearScorePolicy : public Policy {
 public:
  LinearScorePolicy(std::shared_ptr<const FeatureMap> psi, Eigen::VectorXd v,
                    std::string name = "scirl");
  int num_actions() const override { return psi_->num_actions(); }
  int obs_dim() const override { return psi_->obs_dim(); }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  void action_scores(const RowMatrixF& obs, RowMatrixF& scores) const override;
  std::string name() const override { return name_; }
  const Eigen::VectorXd& weights() const { return v_; }
  const FeatureMap& features() const { return *psi_; }

 private:
  std::shared_ptr<const FeatureMap> psi_;
  Eigen::VectorXd v_;
  std::string name_;
};

struct ClassifierResult {
  Eigen::VectorXd w;       // the kept iterate
  double objective = 0;    // J(w)
  int best_iteration = 0;  // 0 = the start w = 0
  int iterations_run = 0;  // < iterations when the subgradient vanished
  // Share of samples whose unaugmented argmax over the classifier's own features is a_i. With the
  // heuristic that is 1 as soon as wᵀμ(s_i,a_i) > 0 — see ScirlResult::train_match instead.
  double train_accuracy = 0;
  std::vector<double> objectives;  // J of every iterate, from w = 0
};

// The structured classifier on given scores' features: mu_all is n × (A·d), block a = μ(s_i,a);
// actions[i] is the label. Ties in the loss-augmented argmax go to a_i, then to the lowest index.
ClassifierResult train_structured_classifier(const RowMatrixD& mu_all,
                                             std::span<const int32_t> actions, int num_actions,
                                             const ScirlSettings& settings);

// The classifier's training features: block a of row i = μ(s_i,a) — model's μ(s_i,a_i) for the
// label, and the heuristic or the model for the others (settings.non_expert_mu).
RowMatrixD scirl_training_mu(const MuModel& model, const RowMatrixF& obs,
                             std::span<const int32_t> actions, const ScirlSettings& settings);

struct ScirlResult {
  std::shared_ptr<const LstdMuModel> expert_mu;  // μ^{π_E}(s,a) = ξᵀψ(s,a)
  ClassifierResult classifier;
  Eigen::VectorXd w;                                // reward weights: r(s,a) = wᵀφ(s,a)
  std::shared_ptr<const LinearScorePolicy> policy;  // the decision rule, v = ξw
  int64_t samples = 0;                              // classifier training samples used
  double train_match = 0;  // the decision rule's top-1 match with a_i on those samples
  double seconds = 0;
};

// SCIRL on a batch of demonstrations. LSTD-μ uses the expert's next actions; fallback (e.g. a BC
// policy) supplies π(·|s′) on the last transition of truncated episodes (expert_next_action_probs)
// and may be null only if every episode terminates. psi = nullptr means ψ = φ.
ScirlResult scirl(const Dataset& data, std::shared_ptr<const FeatureMap> phi,
                  std::shared_ptr<const FeatureMap> psi, const Policy* fallback,
                  const ScirlSettings& settings = {});

}  // namespace batchirl::irl
