// CartPole (v0 and v1 share the class), bit-exact with Gymnasium's classic_control/cartpole.py at
// commit 3f0476a8: Euler integration in float64 with glibc cos/sin, evaluated in the source's
// order; observation = the state rounded to float32.
#pragma once

#include <array>

#include "batchirl/env/classic_control.h"

namespace batchirl {

class CartPole final : public ClassicControlEnv {
 public:
  static constexpr double kGravity = 9.8;
  static constexpr double kMassCart = 1.0;
  static constexpr double kMassPole = 0.1;
  static constexpr double kTotalMass = kMassPole + kMassCart;
  static constexpr double kLength = 0.5;  // half the pole's length
  static constexpr double kPoleMassLength = kMassPole * kLength;
  static constexpr double kForceMag = 10.0;
  static constexpr double kTau = 0.02;  // seconds per step
  static constexpr double kPi = 3.141592653589793;
  static constexpr double kThetaThreshold = 12 * 2 * kPi / 360;  // radians
  static constexpr double kXThreshold = 2.4;
  static constexpr double kResetBound = 0.05;  // every state value ~ U(-0.05, 0.05)

  // spec: "CartPole-v0" or "CartPole-v1" from env_spec (only the time limit differs).
  explicit CartPole(EnvSpec spec);

  std::span<const float> observation() const override { return obs_; }
  std::span<const double> state() const override { return state_; }

 private:
  void draw_start(Pcg64& rng) override;
  StepResult advance(int action) override;
  void assign_state(std::span<const double> state) override;
  void update_observation();

  std::array<double, 4> state_{};  // x, x_dot, theta, theta_dot
  std::array<float, 4> obs_{};     // float-typed (GCC 12 drops (double)(float) roundings)
  // Gymnasium's steps_beyond_terminated: stepping on after termination gives reward 0.0 (its
  // "undefined behaviour" branch, which also logs a warning).
  bool terminated_before_ = false;
};

}  // namespace batchirl
