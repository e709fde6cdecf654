// GMMIL's reward (Kim & Park, AAAI 2018; thesis §5.3): the negated MMD witness between the
// current policy's state-action samples and the expert's, as the authors' code computes it
// (KAIST-AILab/gmmil policyopt/gmmil.py::MMDReward, notes §3). Every choice, in order:
//  - Features. Observations (and, for a Box action space, actions with them, as the authors'
//    Standardizer does on [obs, a]) are standardised with the expert data's mean and std (a
//    constant dimension gets std 1). Box actions: x = [z_obs, z_a, 1]. Discrete actions: the
//    obs-only block [z, (0.01·z)²] is placed in the block of the taken action (|A| blocks, the
//    others zero), then a constant 1: D = |A|·2·obs_dim + 1. No time features (include_time off
//    in train.sh).
//  - Kernel. k(x, y) = mean_i exp(−σ_i ‖x/D − y/D‖²) ("normalisation by dimension"; with the
//    median heuristic it cancels exactly, since σ scales with D², but it is kept for fidelity).
//  - Bandwidths by the median heuristic, mode 3 of train.sh: σ = [σ_π, σ_E] with
//    σ_E = 1/median of the expert–expert squared distances (once) and σ_π = 1/median of the
//    squared distances between M policy points (drawn without replacement, M = the expert count)
//    and the expert points, recomputed every bandwidth_refresh calls (50; the first call
//    included). The median is over the whole matrix, diagonal zeros included, as np.median of
//    the authors' dist_matrix. Above median_max_points points a side, the median is taken on a
//    random subset of that many (the full 10⁴ × 10⁴ matrix would need 800 MB just to sort);
//    the mean embeddings themselves always use every point.
//  - MMD² is the biased (V-statistic) estimate, self-pairs included:
//    mean K_ππ − 2 mean K_πE + mean K_EE.
//  - Cost of policy point x: c(x) = mean_j k(x, x_j^π) − mean_j k(x, x_j^E) (the witness),
//    divided by √MMD² when MMD² > 0, else by the last positive value (1 before any).
//  - r = −c, then the log squashing with rmax = max(0, max r), rmin = min(0, min r) (the
//    authors' reward_bound 0 enters both) and m = (rmax − rmin)·log_margin (1e-4, notes §3):
//    favor_zero_expert_reward (episodes cut off on success, e.g. MountainCar):
//    r' = log((r − rmin + m)/(rmax − rmin + m)) ≤ 0; otherwise
//    r' = −log((rmax − r + m)/(rmax − rmin + m)) ≥ 0. If all r are equal (rmax = rmin = 0, so
//    m = 0) every r' is 0 instead of log(0/0).
//  - Expert data: every data_subsample-th transition of each episode from a random offset in
//    [0, data_subsample) (Ho's subsample, as GMMIL's data_subsamp_freq).
// Kernel sums are computed in blocks of rows with ‖x‖² + ‖y‖² − 2·X·Yᵀ (one GEMM per block, so
// never an N × M matrix in memory), which bench/mmd_bench.cc measures against the naive loop.
// For discrete actions the reward works on GroupedFeatures: two rows of different actions share
// no non-zero feature, so their distance is ‖x‖² + ‖y‖² and their kernel sums factor
// (Σ_j exp(−σ(‖x‖² + ‖y_j‖²)) = exp(−σ‖x‖²)·Σ_j exp(−σ‖y_j‖²)); only same-action pairs need a
// product, over one action's 2·obs_dim columns instead of D. At d = 500 (D = 4001) that is most of
// an iteration's time; the sums equal the dense ones up to rounding.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "batchirl/core/action_space.h"
#include "batchirl/core/rng.h"
#include "batchirl/core/settings.h"
#include "batchirl/core/types.h"
#include "batchirl/data/dataset.h"

namespace batchirl::il {

struct MmdRewardSettings {
  int bandwidth_refresh = 50;  // calls between σ_π refreshes (train.sh's mode 3)
  // Expert transitions kept: every k-th (authors: 20 MuJoCo, 10 CartPole, 5 MountainCar and
  // Acrobot; 5 is the default as for the classic-control discrete tasks).
  int data_subsample = 5;
  bool favor_zero_expert_reward = false;
  bool log_reward = true;    // the log squashing; false: r − rmin (or r − rmax if favour-zero)
  double log_margin = 1e-4;  // ε of m = (rmax − rmin)·ε
  int median_max_points = 2000;
  int block_rows = 256;  // rows of X per GEMM block
  uint64_t seed = 0;     // subsample offsets, median subsets, σ_π's policy points
};
BATCHIRL_SETTINGS(MmdRewardSettings, bandwidth_refresh, data_subsample, favor_zero_expert_reward,
                  log_reward, log_margin, median_max_points, block_rows, seed)
void validate(const MmdRewardSettings& s);

// Rows of features in the form the kernels use (see above): for discrete actions only the
// taken action's block [z, (0.01·z)²] (the constant 1 cancels in every distance), grouped by the
// action; for Box actions the whole row, one group. Already divided by D.
struct GroupedFeatures {
  RowMatrixD u;            // n × 2·obs_dim (discrete) or n × D (Box)
  std::vector<int> group;  // n entries in [0, groups)
  int groups = 1;
  Eigen::Index rows() const { return u.rows(); }
};

// The feature map above, fitted to the expert data's statistics.
class MmdFeatures {
 public:
  // expert_obs (n × obs_dim) and, for a Box space, the expert's actions give the
  // standardisation.
  MmdFeatures(const RowMatrixF& expert_obs, const ActionBatch& expert_actions,
              const ActionSpace& space);
  int dim() const { return dim_; }
  int obs_dim() const { return static_cast<int>(obs_mean_.size()); }
  // One row of features per row of obs (raw observations) and action.
  RowMatrixD operator()(const RowMatrixF& obs, const ActionBatch& actions) const;
  // The same rows divided by D, as GroupedFeatures.
  GroupedFeatures grouped(const RowMatrixF& obs, const ActionBatch& actions) const;

 private:
  ActionSpace space_;
  Eigen::RowVectorXd obs_mean_, obs_std_, act_mean_, act_std_;
  int dim_ = 0;
};

// ‖x_i − y_j‖² for every pair (clamped at 0 against rounding), by blocks of GEMM.
RowMatrixD squared_distances(const RowMatrixD& x, const RowMatrixD& y, int block_rows = 256);
// mean_j k(x_i, y_j) for every row i of x, k the mean over sigmas of exp(−σ‖x − y‖²) (inputs
// already divided by D), computed block by block without storing the Gram matrix.
Eigen::VectorXd kernel_row_means(const RowMatrixD& x, const RowMatrixD& y,
                                 const std::vector<double>& sigmas, int block_rows = 256);
// The same three on grouped rows (equal to the dense forms on the features they stand for, up to
// rounding; Error if the two sides' groups or widths differ).
RowMatrixD squared_distances(const GroupedFeatures& x, const GroupedFeatures& y,
                             int block_rows = 256);
Eigen::VectorXd kernel_row_means(const GroupedFeatures& x, const GroupedFeatures& y,
                                 const std::vector<double>& sigmas, int block_rows = 256);
double median_bandwidth(const GroupedFeatures& x, const GroupedFeatures& y, int max_points,
                        Pcg64& rng, int block_rows = 256);
// Biased MMD² of the two samples.
double mmd2_biased(const RowMatrixD& x, const RowMatrixD& y, const std::vector<double>& sigmas,
                   int block_rows = 256);
// 1 / median of the squared distances between the rows of x and of y (the whole matrix, self
// pairs included), on random subsets of at most max_points rows a side. Error if the median is 0.
double median_bandwidth(const RowMatrixD& x, const RowMatrixD& y, int max_points, Pcg64& rng,
                        int block_rows = 256);
// The squashing above, in place.
void squash_rewards(std::vector<double>& r, bool favor_zero_expert_reward, bool log_reward,
                    double log_margin);

// The expert transitions MmdReward keeps (every k-th of each episode from a random offset), as
// observations and actions.
struct SubsampledExpert {
  RowMatrixF obs;
  ActionBatch actions;
};
SubsampledExpert subsample_expert(const Dataset& expert, int every, Pcg64& rng);

// The reward hook of TRPO (rl/trpo.h's TrpoRewardFn): one call per iteration's batch.
class MmdReward {
 public:
  // Error if the expert data has no transitions, or its kind does not match space.
  MmdReward(const Dataset& expert, const ActionSpace& space, const MmdRewardSettings& settings);

  // rewards ← r' of each (obs, action) row; updates the bandwidths on schedule and mmd2().
  void operator()(const RowMatrixF& obs, const ActionBatch& actions, std::vector<double>& rewards);

  double mmd2() const { return mmd2_; }  // of the last call (NaN before any)
  const std::vector<double>& sigmas() const { return sigmas_; }  // [σ_π, σ_E]
  int calls() const { return calls_; }
  int64_t expert_points() const { return expert_.rows(); }
  const MmdFeatures& features() const { return features_; }

  // What a resumed run needs to continue exactly where a checkpoint was taken (the random
  // draws of a σ_π refresh come from a generator seeded by (seed, call), so none is kept).
  struct State {
    int calls = 0;
    double sigma_pi = 0, last_positive_mmd2 = 1;
  };
  State state() const { return {calls_, sigmas_[0], last_positive_mmd2_}; }
  void restore(const State& s);

 private:
  MmdReward(SubsampledExpert sub, const ActionSpace& space, const MmdRewardSettings& settings);
  void refresh_expert_term();

  MmdRewardSettings settings_;
  MmdFeatures features_;
  GroupedFeatures expert_;
  std::vector<double> sigmas_{0.0, 0.0};
  double kee_mean_ = 0;  // mean K_EE under the current sigmas
  double mmd2_ = std::numeric_limits<double>::quiet_NaN();
  double last_positive_mmd2_ = 1.0;
  int calls_ = 0;
};

}  // namespace batchirl::il
