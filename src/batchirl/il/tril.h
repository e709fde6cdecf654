// Transition-Regularized Imitation Learning (thesis §4.4, Algorithm 5, eq. 4.3): one network with a
// shared tanh trunk, an action head (softmax, cross-entropy) and a next-state head on
// [trunk | onehot(a)], trained on L = CE + λ·L_transition. λ = 0 is plain behaviour cloning.
//
// Network parts (nn/architecture.h): "trunk" = hidden tanh layers + the feature layer (tanh, the
// authors' dim_phi, φ_TRIL(s) ∈ [−1,1]^F); "action" = linear logits; "transition" (λ > 0 only) =
// linear mean of the *normalised* next state from [φ_TRIL(s) | onehot(a)], plus the free vector
// "log_std" (the Gaussian layer's state-independent log-std, init 0; trained only by the NLL loss).
//
// Deliberate choices against the authors' code (notes §1.4): onehot(a), not the raw index, enters
// the transition head; the state normaliser really is fitted (z-score on the train split, clip ±5)
// instead of the identity; the MSE is on the predicted mean (deterministic), not on a sample;
// λ multiplies the transition loss (authors: 0.7·CE + 1.0·MSE, the same ratio up to scale).
//
// Early stopping (the thesis stops "when L_val < δ", δ = 5e-3, which a stochastic expert's CE
// never reaches): every eval_every iterations (and at iterations 0 and the last) the full
// validation loss L_val = CE + λ·L_transition is computed. The best weights (lowest L_val) are
// kept. An evaluation counts as an improvement when L_val < reference − min_improvement; the
// reference is the L_val of the last improvement (+∞ at first). Training stops after `patience`
// evaluations in a row without improvement, or when L_val < stop_below (the thesis's literal rule,
// off by default), or at max_iterations. With a single episode, data/split puts it in both train
// and validation, so L_val is then the training loss (history.overlapping_split says so).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/data/dataset.h"
#include "batchirl/data/split.h"
#include "batchirl/il/online_selection.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"
#include "batchirl/rl/feature_map.h"
#include "batchirl/rl/policy.h"

namespace batchirl::il {

enum class TransitionLoss {
  kMse,  // mean over batch and dimensions of (μ(s,a) − s′)² in normalised units (default)
  kGaussianNll,  // N(μ(s,a), diag(exp(log_std))²) NLL, summed over dimensions, batch mean; also
                 // trains log_std. Its scale differs from the MSE (sum vs mean over dimensions).
};
BATCHIRL_ENUM(TransitionLoss, {TransitionLoss::kMse, "mse"},
              {TransitionLoss::kGaussianNll, "gaussian_nll"})

// How training ends and which weights it keeps.
enum class TrilStopping {
  kValidation,  // early stopping on the validation episodes, best weights kept (the thesis;
                // default)
  kFixed,       // exactly max_iterations steps, the last weights kept: nothing is selected on the
                // validation episodes, so the pipeline's π0 stages train on all of them too
                // (methods/stages.h fit_split); small data, where one validation episode decides
  kKFold,       // k-fold cross-validation of the step count (train_tril_kfold): `folds` networks of
                // max_iterations steps, each validated on its held-out fold at every evaluation;
                // the count with the lowest mean loss is then trained on every episode (discrete)
};
BATCHIRL_ENUM(TrilStopping, {TrilStopping::kValidation, "validation"},
              {TrilStopping::kFixed, "fixed"}, {TrilStopping::kKFold, "kfold"})

// What k-fold cross-validation minimises over the step counts (stopping = "kfold").
enum class KFoldSelect {
  kLoss,  // the mean held-out loss L_val = CE + λ·L_transition (default)
  kTop1,  // the mean held-out top-1 error (1 − action match): the loss can rise while the
          // greedy actions still improve (measured on LunarLander, results/strict-batch/)
};
BATCHIRL_ENUM(KFoldSelect, {KFoldSelect::kLoss, "loss"}, {KFoldSelect::kTop1, "top1"})

struct TrilSettings {
  // Architecture (thesis Table 4.5.3: 2 hidden layers of 128, tanh; authors' dim_phi = 64).
  std::vector<int> hidden = {128, 128};
  int feature_dim = 64;
  double head_gain = 0.01;  // normc gain of both heads (authors' normc(0.01)); trunk uses 1.0
  // Loss L = CE + lambda·L_transition; lambda = 0 → behaviour cloning, no transition head.
  double lambda = 1.4;
  TransitionLoss transition_loss = TransitionLoss::kMse;
  // Optimisation (Table 4.5.3): Adam lr 3e-4, eps 1e-4, batch 64, up to 50 000 iterations.
  nn::AdamSettings adam;
  int batch_size = 64;  // drawn uniformly with replacement from the train split
  int64_t max_iterations = 50000;
  // Validation and early stopping (rule in the file comment).
  int64_t eval_every = 500;
  double min_improvement = 5e-3;  // δ of Table 4.5.3
  int patience = 10;              // evaluations without improvement before stopping
  double stop_below = 0.0;        // stop once L_val < this (0 = off)
  TrilStopping stopping = TrilStopping::kValidation;  // kFixed: no early stopping, last weights
  double train_fraction = 0.7;   // episodes in train (thesis 70/30), split by data/split
  double normalizer_clip = 5.0;  // z-scores clipped to ±clip (authors: 5); 0 = no clipping
  int folds = 5;                 // k of stopping = "kfold" (>= 2)
  KFoldSelect kfold_select = KFoldSelect::kLoss;  // what stopping = "kfold" minimises
  // Whether the untrained network (iteration 0) may be the one kept: by validation stopping when
  // no trained evaluation has a lower validation loss, or as k-fold's count. Its greedy actions
  // are its initialisation's (near-uniform logits), not learned from the data: on CartPole it
  // holds one action and falls in ~9 steps. false: the candidates start at the first trained
  // evaluation (eval_every). true keeps the rule every committed result ran under (the default).
  bool allow_untrained = true;
  uint64_t seed = 0;  // split, initialisation and batch sampling
  bool quiet = true;  // false: progress line on stderr
};

// Throws Error naming the field (e.g. "tril settings: lambda must be >= 0, got -1").
void validate(const TrilSettings& settings);
// quiet is recorded too: it is part of a run's configuration file (it changes no number).
BATCHIRL_SETTINGS(TrilSettings, hidden, feature_dim, head_gain, lambda, transition_loss, adam,
                  batch_size, max_iterations, eval_every, min_improvement, patience, stop_below,
                  stopping, train_fraction, normalizer_clip, seed, quiet, folds, kfold_select,
                  allow_untrained)

struct TrilHistory {
  std::vector<int64_t> iterations;  // iteration of each evaluation (0 = before training)
  std::vector<double> train_loss;   // mean minibatch L since the previous evaluation (NaN at 0)
  std::vector<double> val_loss, val_ce, val_transition;  // L_val and its two terms
  std::vector<double> val_accuracy;                      // top-1 action match on validation
  int64_t iterations_run = 0;
  int64_t best_iteration = 0;  // whose weights the model holds
  double best_val_loss = std::numeric_limits<double>::infinity();
  bool stopped_early = false;      // by patience or stop_below, before max_iterations
  bool overlapping_split = false;  // one episode: validation = train
  int train_transitions = 0, validation_transitions = 0;
  // stopping = "kfold" only: what was folded ("episodes", or "blocks": contiguous blocks of the
  // one episode there is), how many folds, and their mean validation loss at each evaluation
  // (kfold_iterations) and their mean held-out top-1 match; best_iteration is the count chosen
  // (by settings.kfold_select) and then trained on every episode.
  std::string kfold_unit;
  int kfold_folds = 0;
  std::vector<int64_t> kfold_iterations;
  std::vector<double> kfold_mean_val_loss;
  std::vector<double> kfold_mean_val_top1;
  // Online selection only (not batch; train_tril's `selection`). Its selected_step is the
  // best_iteration too.
  SelectionRecord selection;
  bool selected() const { return !selection.empty(); }
};

// The early-stopping rule on its own (so that it can be tested on a scripted loss sequence).
class EarlyStopping {
 public:
  EarlyStopping(double min_improvement, int patience, double stop_below = 0.0);
  // Records one validation loss; returns true when training should stop.
  bool update(double loss);
  bool last_was_best() const { return last_was_best_; }  // lowest loss so far (keep weights)
  double best() const { return best_; }
  int evaluations_without_improvement() const { return bad_; }

 private:
  double min_improvement_, stop_below_;
  int patience_;
  double reference_ = std::numeric_limits<double>::infinity();
  double best_ = std::numeric_limits<double>::infinity();
  int bad_ = 0;
  bool last_was_best_ = false;
};

// The training loop the imitation trainers share (train_tril here, train_continuous_bc in
// il/continuous_bc.h), so that both keep weights by one rule: an evaluation before training, then
// every s.eval_every steps and at the last; stopping by s.stopping (kValidation: EarlyStopping;
// kFixed: every step, the last weights) and s.allow_untrained (false: the evaluation at 0 is no
// candidate). `step()` takes one minibatch step; `evaluate(iteration)` records an evaluation and
// returns its validation loss; `keep(iteration, loss)` records the evaluation whose weights are
// kept. `after_step(iteration)`, if given, runs after each step and its evaluation (online
// selection's hook). On return `net` holds the kept weights.
struct StoppingLoopResult {
  int64_t iterations_run = 0;
  bool stopped_early = false;  // by patience or stop_below, before max_iterations
};
StoppingLoopResult run_stopping_loop(nn::Network<float>& net, const TrilSettings& s,
                                     const std::function<void()>& step,
                                     const std::function<double(int64_t)>& evaluate,
                                     const std::function<void(int64_t, double)>& keep,
                                     const std::function<void(int64_t)>& after_step = {});

struct TrilModel {
  TrilSettings settings;
  nn::Network<float> network;
  nn::Normalizer normalizer;  // the network sees normalizer.apply(raw observation)
  int obs_dim = 0, num_actions = 0;
  TrilHistory history;

  bool has_transition_head() const { return network.architecture().part_index("transition") >= 0; }
  int feature_dim() const { return network.output_dim(network.part("trunk")); }
  // Each takes raw observations (n × obs_dim); Error on a width mismatch or a bad action.
  RowMatrixF normalise(const RowMatrixF& obs) const;
  RowMatrixF trunk_features(const RowMatrixF& obs) const;  // φ_TRIL(s) ∈ [−1,1]^F (tanh)
  RowMatrixF action_logits(const RowMatrixF& obs) const;
  // Predicted mean next state in raw units (un-normalised); Error when λ = 0 (no head).
  RowMatrixF predict_next_state(const RowMatrixF& obs, std::span<const int32_t> actions) const;
};

// Builds the network's shape for obs_dim, num_actions (no transition part when lambda = 0).
nn::Architecture tril_architecture(const TrilSettings& settings, int obs_dim, int num_actions);

// Algorithm 5 on a discrete-action dataset (raw observations; normalisation is done here).
// Error for bad settings, an empty or continuous-action dataset, or inconsistent dimensions.
TrilModel train_tril(const Dataset& data, const TrilSettings& settings = {});
// Behaviour cloning ("IL (not regularised)" in Table 4.5.2): train_tril with lambda = 0.
TrilModel train_bc(const Dataset& data, TrilSettings settings = {});
// The same on a given train/validation split (the pipeline's: every stage of a run sees the same
// episodes); settings.train_fraction is then not used.
// With stopping = "kfold" both run train_tril_kfold on every episode of the split (train ∪
// validation).
// Online selection (not batch; methods/run_settings.h OnlineSelectionSettings), with stopping =
// "fixed" only, since it replaces early stopping: every selection.every steps (and at the last)
// selection.score rates the network, and the model holds the best-rated weights (ties to the
// later; history.selection.selected_step), not the last. It draws nothing from the training
// streams, so those weights are the ones a fixed run of selected_step steps ends with. Error with
// another stopping rule.
TrilModel train_tril(const Split& split, const TrilSettings& settings = {},
                     const QSelection& selection = {});
TrilModel train_bc(const Split& split, TrilSettings settings = {},
                   const QSelection& selection = {});

// stopping = "kfold": chooses the number of steps by k-fold cross-validation and trains on every
// episode of `data` for that many. Folds are whole episodes, shuffled with the seed, when there
// are >= 2 (k = min(folds, E): leave-one-episode-out below `folds`); a single episode is cut
// into `folds` contiguous blocks (neighbouring blocks are correlated: the estimate is optimistic,
// but it is the only split one episode allows). Each fold trains max_iterations steps on the
// others (no early stopping), validated on it every eval_every; the count with the lowest mean
// validation loss (or top-1 error, kfold_select; the earliest on ties; 0 = the untrained network,
// a candidate only with allow_untrained) is trained on all of data.
// Cost: folds · max_iterations + the chosen count. The history records the folds' mean curve.
TrilModel train_tril_kfold(const Dataset& data, const TrilSettings& settings);

// The loss of eq. 4.3 on one batch of normalised inputs, with its gradient: used by training and,
// in double precision, by the gradient test. Buffers are reused between calls.
template <typename T>
class TrilObjective {
 public:
  struct Terms {
    double total = 0, ce = 0, transition = 0;
  };
  TrilObjective(double lambda, TransitionLoss loss) : lambda_(lambda), loss_(loss) {}
  // x, next: normalised (batch × obs_dim). With grads = true, adds dL/dθ to net.grads() (the
  // caller zeroes them). The transition term is skipped when the network has no transition part.
  Terms evaluate(nn::Network<T>& net, const nn::ConstMatrixRef<T>& x, std::span<const int> actions,
                 const nn::ConstMatrixRef<T>& next, bool grads);

 private:
  double lambda_;
  TransitionLoss loss_;
  nn::RowMatrix<T> onehot_, d_logits_, d_mean_, d_trunk_;
  nn::Vector<T> d_log_std_;
};

// π0: the softmax of the action head, on raw observations. Holds its own copy of the weights.
class TrilPolicy : public Policy {
 public:
  explicit TrilPolicy(const TrilModel& model);
  TrilPolicy(nn::Network<float> network, nn::Normalizer normalizer, std::string name);
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override;
  std::string name() const override { return name_; }  // "tril", or "bc" when lambda = 0

 private:
  nn::Network<float> network_;
  nn::Normalizer normalizer_;
  int action_part_ = 0, obs_dim_ = 0, num_actions_ = 0;
  std::string name_;
};

// TRIL's reward features φ(s,a), from the trunk's feature layer h(s) = tanh(...) ∈ [−1,1]^F.
// The thesis assumes φ ∈ [0,1]^d (with ‖w‖ ≤ 1, Abbeel & Ng's bound); the authors used
// [h(s), onehot(a)] ∈ [−1,1]^F × {0,1}^|A|. Modes:
//   kTrunkOnehot (default, "trunk_onehot"):  [(h+1)/2, onehot(a)] ∈ [0,1]^{F+|A|}
//   kTrunkByAction ("trunk_by_action"):      (h+1)/2 in block a of F·|A| dims, zeros elsewhere
//   kAuthors ("authors"):                    [h, onehot(a)]  (not in [0,1])
enum class TrilFeatureMode { kTrunkOnehot, kTrunkByAction, kAuthors };
BATCHIRL_ENUM(TrilFeatureMode, {TrilFeatureMode::kTrunkOnehot, "trunk_onehot"},
              {TrilFeatureMode::kTrunkByAction, "trunk_by_action"},
              {TrilFeatureMode::kAuthors, "authors"})

class TrilFeatures : public FeatureMap {
 public:
  explicit TrilFeatures(const TrilModel& model,
                        TrilFeatureMode mode = TrilFeatureMode::kTrunkOnehot);
  int dim() const override;
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  int feature_dim() const { return feature_dim_; }
  TrilFeatureMode mode() const { return mode_; }
  // Error if sizes disagree or an action is outside [0, num_actions).
  void features(const RowMatrixF& obs, std::span<const int32_t> actions,
                RowMatrixD& out) const override;
  std::string name() const override;  // "tril:<mode>"

 private:
  nn::Network<float> network_;
  nn::Normalizer normalizer_;
  TrilFeatureMode mode_;
  int trunk_part_ = 0, obs_dim_ = 0, num_actions_ = 0, feature_dim_ = 0;
};

// A model file (nn/model_io.h, float32) whose metadata is JSON {"kind": "tril", "obs_dim",
// "num_actions", "settings", "history"}; the normaliser travels as the file's normaliser.
// load_tril checks that the file is a TRIL model and that every part has the expected shape.
void save_tril(const std::filesystem::path& path, const TrilModel& model);
TrilModel load_tril(const std::filesystem::path& path);

}  // namespace batchirl::il
