// MountainCar-v0, bit-exact with Gymnasium's classic_control/mountain_car.py at commit 3f0476a8:
// float64 velocity/position update with math.cos (glibc), clips, the inelastic left wall;
// observation = the state rounded to float32.
#pragma once

#include <array>

#include "batchirl/env/classic_control.h"

namespace batchirl {

class MountainCar final : public ClassicControlEnv {
 public:
  static constexpr double kMinPosition = -1.2;
  static constexpr double kMaxPosition = 0.6;
  static constexpr double kMaxSpeed = 0.07;
  static constexpr double kGoalPosition = 0.5;
  static constexpr double kGoalVelocity = 0.0;  // a constructor argument in Gymnasium; default
  static constexpr double kForce = 0.001;
  static constexpr double kGravity = 0.0025;
  static constexpr double kResetLow = -0.6;  // position ~ U(-0.6, -0.4), velocity = 0
  static constexpr double kResetHigh = -0.4;

  explicit MountainCar(EnvSpec spec);

  std::span<const float> observation() const override { return obs_; }
  std::span<const double> state() const override { return state_; }

 private:
  void draw_start(Pcg64& rng) override;
  StepResult advance(int action) override;
  void assign_state(std::span<const double> state) override;
  void update_observation();

  std::array<double, 2> state_{};  // position, velocity
  std::array<float, 2> obs_{};
};

}  // namespace batchirl
