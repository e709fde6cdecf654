#include "batchirl/env/mountain_car.h"

#include <algorithm>
#include <cmath>

namespace batchirl {

MountainCar::MountainCar(EnvSpec spec) : ClassicControlEnv(std::move(spec)) {
  update_observation();
}

void MountainCar::draw_start(Pcg64& rng) {
  state_ = {rng.uniform(kResetLow, kResetHigh), 0.0};
  update_observation();
}

void MountainCar::assign_state(std::span<const double> state) {
  state_ = {state[0], state[1]};
  update_observation();
}

void MountainCar::update_observation() {
  obs_[0] = static_cast<float>(state_[0]);
  obs_[1] = static_cast<float>(state_[1]);
}

StepResult MountainCar::advance(int action) {
  auto [position, velocity] = state_;
  // Python's `velocity += rhs` sums the right-hand side first.
  velocity += (action - 1) * kForce + std::cos(3 * position) * (-kGravity);
  velocity = std::clamp(velocity, -kMaxSpeed, kMaxSpeed);
  position += velocity;
  position = std::clamp(position, kMinPosition, kMaxPosition);
  if (position == kMinPosition && velocity < 0) velocity = 0;
  state_ = {position, velocity};
  update_observation();

  StepResult result;
  result.terminated = position >= kGoalPosition && velocity >= kGoalVelocity;
  result.reward = -1.0;
  return result;
}

}  // namespace batchirl
