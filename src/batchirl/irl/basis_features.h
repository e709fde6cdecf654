// Hand-made feature maps of the LSTD-mu / SCIRL baselines (thesis section 4.5.1):
// phi(s, a) = onehot(a) (x) psi(s), with psi 25 Gaussian kernels for MountainCar (75 dims) or 100
// random Fourier features, 25 for each RBF gamma in {0.1, 0.5, 1, 5}, for CartPole and Acrobot
// (sklearn RBFSampler: z(x) = sqrt(2/D) cos(Wx + b), W ~ N(0, 2 gamma), b ~ U(0, 2 pi)).
// Both are fitted on states drawn uniformly from the observation box, standardised first.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "batchirl/core/rng.h"

namespace batchirl::irl {

// n states (rows) drawn uniformly from [low, high]; a bound with |value| >= 1e30 (Gymnasium's
// float32-max "unbounded" velocities) makes that coordinate N(0, 1) instead, because a uniform
// draw over +-3e38 would standardise every real state to 0.
Eigen::MatrixXd sample_box(std::span<const float> low, std::span<const float> high, std::size_t n,
                           Pcg64& rng);

struct GaussianKernelSettings {
  int components = 25;          // thesis: 25 for MountainCar
  int fit_samples = 10000;      // states drawn from the box to place the centres
  int kmeans_iterations = 100;  // Lloyd iterations (stops early at a fixed point)
  uint64_t seed = 0;
};

struct RandomFourierSettings {
  std::vector<double> gammas = {0.1, 0.5, 1.0, 5.0};  // thesis: 25 components for each
  int components_per_gamma = 25;
  int fit_samples = 10000;  // states drawn from the box for the standardiser
  uint64_t seed = 0;
};

// State basis psi plus the action one-hot: feature(s, a) has num_actions * state_dim() entries,
// block a holding psi(s) and the others zero.
class BasisFeatures {
 public:
  // Centres by k-means (k-means++ start) on standardised box samples; one bandwidth sigma = the
  // median distance between centres; psi_k(s) = exp(-|s~ - c_k|^2 / (2 sigma^2)).
  static BasisFeatures gaussian_kernel(std::span<const float> low, std::span<const float> high,
                                       int num_actions,
                                       const GaussianKernelSettings& settings = {});
  static BasisFeatures gaussian_kernel(const Eigen::MatrixXd& states, int num_actions,
                                       const GaussianKernelSettings& settings = {});
  // One RBFSampler block per gamma, concatenated (block scale sqrt(2 / components_per_gamma)).
  static BasisFeatures random_fourier(std::span<const float> low, std::span<const float> high,
                                      int num_actions, const RandomFourierSettings& settings = {});
  static BasisFeatures random_fourier(const Eigen::MatrixXd& states, int num_actions,
                                      const RandomFourierSettings& settings = {});

  int obs_dim() const { return static_cast<int>(mean_.size()); }
  int state_dim() const;  // size of psi
  int num_actions() const { return num_actions_; }
  int dim() const { return num_actions_ * state_dim(); }

  Eigen::VectorXd state_features(std::span<const float> obs) const;
  Eigen::VectorXd state_features(const Eigen::VectorXd& obs) const;
  Eigen::VectorXd features(std::span<const float> obs, int action) const;

  // Fitted parameters, for tests and checkpoints.
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::VectorXd& scale() const { return scale_; }
  const Eigen::MatrixXd& centres() const { return centres_; }  // gaussian: k x obs_dim
  double sigma() const { return sigma_; }
  const Eigen::MatrixXd& weights() const { return weights_; }  // fourier: D x obs_dim
  const Eigen::VectorXd& offsets() const { return offsets_; }

 private:
  enum class Kind { kGaussian, kFourier };
  BasisFeatures() = default;
  void fit_standardiser(const Eigen::MatrixXd& states, int num_actions);

  Kind kind_ = Kind::kGaussian;
  int num_actions_ = 0;
  Eigen::VectorXd mean_, scale_;
  Eigen::MatrixXd centres_;
  double sigma_ = 1.0;
  Eigen::MatrixXd weights_;
  Eigen::VectorXd offsets_;
  Eigen::VectorXd row_scale_;  // sqrt(2 / D_block) for each Fourier row
};

}  // namespace batchirl::irl
