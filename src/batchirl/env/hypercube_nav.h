// The synthetic navigation task of the thesis (§5.4.2): a continuous state in the unit hypercube
// [0, 1]^d, four discrete actions, start at the origin, goal at the far corner (1, …, 1), √d
// away; with a small probability a uniformly random action is taken instead of the chosen one;
// the hand-crafted expert alternates "right" and "up". The thesis leaves the geometry open; the
// choices made here, so that every corner of the cube is reachable with four actions:
//  - Axes. The d coordinates are split into two groups, A = [0, ⌈d/2⌉) and B = [⌈d/2⌉, d).
//    Action 0 "right" adds one step to every coordinate of A, 1 "up" to every coordinate of B,
//    2 "left" and 3 "down" subtract one; each coordinate is clipped to [0, 1]. The agent thus
//    moves on a 2-d lattice embedded along the cube's diagonal directions, and the expert's
//    trajectories lie around the diagonal, as the thesis describes. With d = 1 group B is empty
//    and "up"/"down" do nothing.
//  - Step 1/grid with grid = 10: the position of a group is (its count)/grid, kept as integer
//    counts so that the lattice is exact (no drift of 0.1 + 0.1 + …).
//  - Goal radius: the far corner itself (every count = grid), i.e. ‖s − 1‖∞ < step/2.
//  - Reward −1 per step, terminated on reaching the goal: the return is −(steps to goal).
//  - Slip probability 0.1 ("a small probability"), the random action uniform over all four.
//  - Time limit 100 steps (5× the expert's 20 noise-free steps; the slipping expert needs
//    about 22).
//  - Observation noise (variant): obs = s + ε, ε ~ N(0, δ² I) drawn afresh every step (thesis:
//    δ ∈ {0.01, 1.0} at d = 50); the state itself is never noisy.
//  - Nuisance (variant): k extra observation dimensions, a vector u ~ U(0, 1)^k drawn at each
//    reset independently of the state, observed as u + N(0, 0.01² I) per step (near-constant
//    within an episode); thesis at d = 5, here with k = 5.
// The state (state_dim = d + k) is the positions and u; set_state rounds positions to the lattice.
// The expert sees the state (hypercube_expert_action), never the noisy observation.
#pragma once

#include <span>
#include <vector>

#include "batchirl/env/classic_control.h"

namespace batchirl {

struct HypercubeNavConfig {
  int dim = 5;
  int grid = 10;           // steps per side: step = 1/grid
  double slip = 0.1;       // probability of a uniformly random action instead
  double obs_noise = 0.0;  // δ of the isotropic observation noise
  int nuisance_dim = 0;    // k
  double nuisance_jitter = 0.01;
};

class HypercubeNav final : public ClassicControlEnv {
 public:
  static constexpr int kNumActions = 4;
  static constexpr int kRight = 0, kUp = 1, kLeft = 2, kDown = 3;
  static constexpr int kMaxEpisodeSteps = 100;

  // The spec of this config (id given by the registry).
  static EnvSpec make_spec(std::string id, const HypercubeNavConfig& config);
  HypercubeNav(EnvSpec spec, const HypercubeNavConfig& config);

  std::span<const float> observation() const override { return obs_; }
  std::span<const double> state() const override { return state_; }
  const HypercubeNavConfig& config() const { return config_; }
  // Lattice counts of groups A and B (0..grid).
  int count_a() const { return count_a_; }
  int count_b() const { return count_b_; }
  bool at_goal() const {
    return count_a_ == config_.grid && (count_b_ == config_.grid || size_b() == 0);
  }
  // Steps the noise-free expert needs from the origin: grid per non-empty group.
  int expert_steps_without_slip() const { return config_.grid * (size_b() > 0 ? 2 : 1); }

 private:
  int size_a() const { return (config_.dim + 1) / 2; }
  int size_b() const { return config_.dim / 2; }
  void draw_start(Pcg64& rng) override;
  StepResult advance(int action) override;
  void assign_state(std::span<const double> state) override;
  void update_state_and_observation(bool draw_noise = true);

  HypercubeNavConfig config_;
  int count_a_ = 0, count_b_ = 0;
  std::vector<double> nuisance_;
  std::vector<double> state_;
  std::vector<float> obs_;
};

// The hand-crafted expert on the true state of a HypercubeNav: the lagging group moves (right
// on a tie), so from the origin it alternates right, up, right, …; a group at the goal side stays.
int hypercube_expert_action(const HypercubeNav& env);

// Time to goal of a set of episodes normalised by the expert's (Table 5.4.1's metric): episodes
// that never reach the goal count with the time limit.
double normalized_time_to_goal(double mean_steps, double expert_mean_steps);

}  // namespace batchirl
