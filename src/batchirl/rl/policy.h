// The policy interface every stage hands to the next: π(a|s) for a batch of raw observations.
// A policy owns whatever normalisation it needs, so callers always pass raw observations.
// Discrete policies give the table π(·|s) (probabilities); any policy can act and give
// log π(a|s), which is how Box policies (rl/gaussian_policy.h) take part.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/action_space.h"
#include "batchirl/core/rng.h"
#include "batchirl/core/types.h"

namespace batchirl {

class Policy {
 public:
  virtual ~Policy() = default;
  // Discrete: |A|. Box policies: 0.
  virtual int num_actions() const = 0;
  virtual int obs_dim() const = 0;
  // Default: Discrete(num_actions()).
  virtual ActionSpace action_space() const { return ActionSpace::discrete(num_actions()); }
  // probs (n x num_actions) = π(·|s) for each row of obs (n x obs_dim). Greedy policies give
  // one-hot rows. Rows sum to 1. Box policies have no such table and throw Error.
  virtual void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const = 0;
  // One action per row of obs into actions: the greedy one when rng is null, else a draw from
  // π(·|s) using rng. Default (Discrete): argmax of probabilities() (ties to the lowest index),
  // or sample_index on one uniform draw per row, the rule rollouts have always used.
  virtual void act(const RowMatrixF& obs, Pcg64* rng, ActionBatch& actions) const;
  // out[i] = log π(a_i|s_i) for each row (a density for Box actions), in double. Default
  // (Discrete): the log of probabilities(); -inf where a greedy policy gives an action 0.
  // Error if the actions are not of action_space() or their count differs from obs.rows().
  virtual void log_prob(const RowMatrixF& obs, const ActionBatch& actions,
                        std::vector<double>& out) const;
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

// Error unless actions holds n actions of space (kind, Discrete index range, Box width); who
// prefixes the message.
void check_actions(const ActionBatch& actions, const ActionSpace& space, int64_t n,
                   const std::string& who);

// Abbeel & Ng's mixture of policies with weights λ. probabilities() is the per-state average
// Σ_j λ_j π_j(·|s); an actor that follows the mixture in the apprenticeship-learning sense picks
// one component per episode (see rl/rollout.h), whose feature expectation is Σ_j λ_j μ_j.
// Components must share one action space. With Box components the per-state mixture has no
// probability table: log_prob is log Σ_j λ_j π_j(a|s), act draws a component per row then its
// action, and greedy acting is an Error (a mixture of Gaussians has no single greedy action).
class MixturePolicy : public Policy {
 public:
  MixturePolicy(std::vector<std::shared_ptr<const Policy>> components, std::vector<double> weights);
  int num_actions() const override { return components_.front()->num_actions(); }
  int obs_dim() const override { return components_.front()->obs_dim(); }
  ActionSpace action_space() const override { return components_.front()->action_space(); }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  void act(const RowMatrixF& obs, Pcg64* rng, ActionBatch& actions) const override;
  void log_prob(const RowMatrixF& obs, const ActionBatch& actions,
                std::vector<double>& out) const override;
  std::string name() const override { return "mixture"; }
  const std::vector<std::shared_ptr<const Policy>>& components() const { return components_; }
  const std::vector<double>& weights() const { return weights_; }

 private:
  std::vector<std::shared_ptr<const Policy>> components_;
  std::vector<double> weights_;
};

}  // namespace batchirl
