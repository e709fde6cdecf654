// Acrobot-v1 ("book" dynamics, no torque noise), bit-exact with Gymnasium's
// classic_control/acrobot.py at commit 3f0476a8: one RK4 step of the two-link equations in
// float64 (numpy `x**2` is C pow, kept via a volatile exponent), angle wrap and velocity clamps.
#pragma once

#include <array>

#include "batchirl/env/classic_control.h"

namespace batchirl {

class Acrobot final : public ClassicControlEnv {
 public:
  static constexpr double kPi = 3.141592653589793;
  static constexpr double kDt = 0.2;
  static constexpr double kLinkLength1 = 1.0;
  static constexpr double kLinkLength2 = 1.0;  // not used by the dynamics (as in Gymnasium)
  static constexpr double kLinkMass1 = 1.0;
  static constexpr double kLinkMass2 = 1.0;
  static constexpr double kLinkComPos1 = 0.5;  // centre of mass of each link
  static constexpr double kLinkComPos2 = 0.5;
  static constexpr double kLinkMoi = 1.0;  // moment of inertia of each link
  static constexpr double kGravity = 9.8;
  static constexpr double kMaxVel1 = 4 * kPi;
  static constexpr double kMaxVel2 = 9 * kPi;
  static constexpr std::array<double, 3> kAvailTorque = {-1.0, 0.0, +1};
  static constexpr double kResetBound = 0.1;  // every state value ~ U(-0.1, 0.1), as float32

  explicit Acrobot(EnvSpec spec);

  // Observation [cos t1, sin t1, cos t2, sin t2, dt1, dt2].
  std::span<const float> observation() const override { return obs_; }
  // Internal (theta1, theta2, dtheta1, dtheta2).
  std::span<const double> state() const override { return state_; }

  // Sets a float32 state the way reset() stores it. Gymnasium keeps reset's state as a float32
  // array, so that observation's cos/sin are numpy's float32 ones (numpy_float32_trig.h, not
  // glibc cosf/sinf) until the first step promotes the state to float64.
  void set_state_float32(std::span<const float> state, int elapsed_steps = 0);

 private:
  using Augmented = std::array<double, 5>;  // state plus the torque (derivative 0)

  void draw_start(Pcg64& rng) override;
  StepResult advance(int action) override;
  void assign_state(std::span<const double> state) override;
  static Augmented dsdt(const Augmented& s);
  void observe_float64();
  void observe_float32(const std::array<float, 4>& s);

  std::array<double, 4> state_{};
  std::array<float, 6> obs_{};
};

}  // namespace batchirl
