// The policy interface every stage hands to the next: π(a|s) for a batch of raw observations.
// A policy owns whatever normalisation it needs, so callers always pass raw observations.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/core/types.h"

namespace batchirl {

class Policy {
 public:
  virtual ~Policy() = default;
  virtual int num_actions() const = 0;
  virtual int obs_dim() const = 0;
  // probs (n x num_actions) = π(·|s) for each row of obs (n x obs_dim). Greedy policies give
  // one-hot rows. Rows sum to 1.
  virtual void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const = 0;
  // Scores that rank actions for top-k matching (default: the probabilities). Q-policies rank by
  // Q-values so that top-3 is meaningful even though their probabilities are one-hot.
  virtual void action_scores(const RowMatrixF& obs, RowMatrixF& scores) const {
    probabilities(obs, scores);
  }
  // A short name for logs and results ("tril", "dqn", "mixture", ...).
  virtual std::string name() const = 0;
};

// Index of the largest value; ties go to the lowest index (as numpy.argmax).
int argmax(std::span<const float> values);
// Draws an index from a probability row by inverse CDF on one uniform draw.
int sample_index(std::span<const float> probs, Pcg64& rng);

// π(a|s) = 1/|A|.
class RandomPolicy : public Policy {
 public:
  RandomPolicy(int obs_dim, int num_actions);
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  std::string name() const override { return "random"; }

 private:
  int obs_dim_, num_actions_;
};

// Abbeel & Ng's mixture of policies with weights λ. probabilities() is the per-state average
// Σ_j λ_j π_j(·|s); an actor that follows the mixture in the apprenticeship-learning sense picks
// one component per episode (see rl/rollout.h), whose feature expectation is Σ_j λ_j μ_j.
class MixturePolicy : public Policy {
 public:
  MixturePolicy(std::vector<std::shared_ptr<const Policy>> components, std::vector<double> weights);
  int num_actions() const override { return components_.front()->num_actions(); }
  int obs_dim() const override { return components_.front()->obs_dim(); }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  std::string name() const override { return "mixture"; }
  const std::vector<std::shared_ptr<const Policy>>& components() const { return components_; }
  const std::vector<double>& weights() const { return weights_; }

 private:
  std::vector<std::shared_ptr<const Policy>> components_;
  std::vector<double> weights_;
};

}  // namespace batchirl
