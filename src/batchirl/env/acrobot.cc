#include "batchirl/env/acrobot.h"

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/env/numpy_float32_trig.h"

namespace batchirl {
namespace {

// numpy's float64 `x**2` calls C pow, which differs from x*x in the last bit for ~0.08 % of
// inputs; GCC folds pow(x, 2.0) into x*x unless the exponent is opaque.
double pow2(double x) {
  volatile double two = 2.0;
  return std::pow(x, two);
}

// Gymnasium's wrap(x, m, M): shift by whole periods until x lies in [m, M].
double wrap(double x, double m, double big_m) {
  const double diff = big_m - m;
  while (x > big_m) x = x - diff;
  while (x < m) x = x + diff;
  return x;
}

// Gymnasium's bound(x, m, M) = min(max(x, m), M) with Python's min/max tie rules.
double bound(double x, double m, double big_m) {
  const double lo = m > x ? m : x;
  return big_m < lo ? big_m : lo;
}

}  // namespace

Acrobot::Acrobot(EnvSpec spec) : ClassicControlEnv(std::move(spec)) { observe_float64(); }

void Acrobot::draw_start(Pcg64& rng) {
  std::array<float, 4> s;
  for (float& v : s) v = static_cast<float>(rng.uniform(-kResetBound, kResetBound));
  for (std::size_t i = 0; i < 4; ++i) state_[i] = s[i];
  observe_float32(s);
}

void Acrobot::assign_state(std::span<const double> state) {
  for (std::size_t i = 0; i < 4; ++i) state_[i] = state[i];
  observe_float64();
}

void Acrobot::set_state_float32(std::span<const float> state, int elapsed_steps) {
  require(state.size() == 4, "{}: set_state_float32 got {} values, need 4", spec().id,
          state.size());
  std::array<double, 4> wide;
  std::array<float, 4> s;
  for (std::size_t i = 0; i < 4; ++i) {
    s[i] = state[i];
    wide[i] = state[i];
  }
  set_state(wide, elapsed_steps);
  observe_float32(s);
}

void Acrobot::observe_float64() {
  obs_ = {static_cast<float>(std::cos(state_[0])), static_cast<float>(std::sin(state_[0])),
          static_cast<float>(std::cos(state_[1])), static_cast<float>(std::sin(state_[1])),
          static_cast<float>(state_[2]),           static_cast<float>(state_[3])};
}

void Acrobot::observe_float32(const std::array<float, 4>& s) {
  obs_ = {numpy_cos_f32(s[0]),
          numpy_sin_f32(s[0]),
          numpy_cos_f32(s[1]),
          numpy_sin_f32(s[1]),
          s[2],
          s[3]};
}

Acrobot::Augmented Acrobot::dsdt(const Augmented& s_augmented) {
  const double m1 = kLinkMass1, m2 = kLinkMass2, l1 = kLinkLength1;
  const double lc1 = kLinkComPos1, lc2 = kLinkComPos2, I1 = kLinkMoi, I2 = kLinkMoi;
  const double g = kGravity, pi = kPi;
  const double a = s_augmented[4];
  const double theta1 = s_augmented[0], theta2 = s_augmented[1];
  const double dtheta1 = s_augmented[2], dtheta2 = s_augmented[3];

  // Squares of the constants (0.25, 1.0) are exact, so pow and * agree there; only the squares of
  // state-dependent values need pow's rounding.
  const double lc1_sq = lc1 * lc1, lc2_sq = lc2 * lc2, l1_sq = l1 * l1;
  // Each repeated call once (same value; libm calls are not merged by the compiler under errno).
  const double cos_theta2 = std::cos(theta2), sin_theta2 = std::sin(theta2);
  const double d1 = m1 * lc1_sq + m2 * (l1_sq + lc2_sq + 2 * l1 * lc2 * cos_theta2) + I1 + I2;
  const double d2 = m2 * (lc2_sq + l1 * lc2 * cos_theta2) + I2;
  const double phi2 = m2 * lc2 * g * std::cos(theta1 + theta2 - pi / 2.0);
  const double phi1 = -m2 * l1 * lc2 * pow2(dtheta2) * sin_theta2 -
                      2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * sin_theta2 +
                      (m1 * lc1 + m2 * l1) * g * std::cos(theta1 - pi / 2) + phi2;
  // "book" variant (Gymnasium's default).
  const double ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * pow2(dtheta1) * sin_theta2 - phi2) /
                          (m2 * lc2_sq + I2 - pow2(d2) / d1);
  const double ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
  return {dtheta1, dtheta2, ddtheta1, ddtheta2, 0.0};
}

StepResult Acrobot::advance(int action) {
  const double torque = kAvailTorque[static_cast<std::size_t>(action)];
  const Augmented y0 = {state_[0], state_[1], state_[2], state_[3], torque};

  // Gymnasium's rk4 over t = [0, dt]: one classic step, elementwise numpy arithmetic.
  const double dt = kDt - 0.0;
  const double dt2 = dt / 2.0;
  auto axpy = [](const Augmented& y, double h, const Augmented& k) {
    Augmented out;
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = y[i] + h * k[i];
    return out;
  };
  const Augmented k1 = dsdt(y0);
  const Augmented k2 = dsdt(axpy(y0, dt2, k1));
  const Augmented k3 = dsdt(axpy(y0, dt2, k2));
  const Augmented k4 = dsdt(axpy(y0, dt, k3));
  Augmented ns;
  for (std::size_t i = 0; i < ns.size(); ++i) {
    ns[i] = y0[i] + dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }

  state_[0] = wrap(ns[0], -kPi, kPi);
  state_[1] = wrap(ns[1], -kPi, kPi);
  state_[2] = bound(ns[2], -kMaxVel1, kMaxVel1);
  state_[3] = bound(ns[3], -kMaxVel2, kMaxVel2);
  observe_float64();

  StepResult result;
  result.terminated = -std::cos(state_[0]) - std::cos(state_[1] + state_[0]) > 1.0;
  result.reward = result.terminated ? 0.0 : -1.0;
  return result;
}

}  // namespace batchirl
