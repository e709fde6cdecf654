#include "batchirl/env/cartpole.h"

#include <cmath>

namespace batchirl {

CartPole::CartPole(EnvSpec spec) : ClassicControlEnv(std::move(spec)) { update_observation(); }

void CartPole::draw_start(Pcg64& rng) {
  for (double& v : state_) v = rng.uniform(-kResetBound, kResetBound);
  terminated_before_ = false;
  update_observation();
}

void CartPole::assign_state(std::span<const double> state) {
  for (std::size_t i = 0; i < state_.size(); ++i) state_[i] = state[i];
  terminated_before_ = false;
  update_observation();
}

void CartPole::update_observation() {
  for (std::size_t i = 0; i < state_.size(); ++i) obs_[i] = static_cast<float>(state_[i]);
}

StepResult CartPole::advance(int action) {
  auto [x, x_dot, theta, theta_dot] = state_;
  const double force = action == 1 ? kForceMag : -kForceMag;
  const double costheta = std::cos(theta);
  const double sintheta = std::sin(theta);
  // np.square is x*x.
  const double temp = (force + kPoleMassLength * (theta_dot * theta_dot) * sintheta) / kTotalMass;
  const double thetaacc = (kGravity * sintheta - costheta * temp) /
                          (kLength * (4.0 / 3.0 - kMassPole * (costheta * costheta) / kTotalMass));
  const double xacc = temp - kPoleMassLength * thetaacc * costheta / kTotalMass;
  // Euler (Gymnasium's default kinematics_integrator).
  x = x + kTau * x_dot;
  x_dot = x_dot + kTau * xacc;
  theta = theta + kTau * theta_dot;
  theta_dot = theta_dot + kTau * thetaacc;
  state_ = {x, x_dot, theta, theta_dot};
  update_observation();

  StepResult result;
  result.terminated =
      x < -kXThreshold || x > kXThreshold || theta < -kThetaThreshold || theta > kThetaThreshold;
  if (!result.terminated) {
    result.reward = 1.0;
  } else if (!terminated_before_) {
    terminated_before_ = true;
    result.reward = 1.0;
  } else {
    result.reward = 0.0;
  }
  return result;
}

}  // namespace batchirl
