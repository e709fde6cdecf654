// Reacher-v5 (Gymnasium's mujoco/reacher_v5.py): a two-link planar arm whose fingertip should
// reach a random target, simulated with MuJoCo (Debian's libmujoco-dev 2.2.2; registered only in
// builds with BATCHIRL_WITH_MUJOCO). What is matched, and how:
//  - Model. Our own MJCF (embedded in reacher.cc, loaded from memory through MuJoCo's virtual
//    file system, so nothing is looked up at run time), written from the published facts of
//    Gymnasium's reacher.xml: links 0.1 (capsule, radius 0.01) and 0.1 + a fingertip body 0.11
//    from the elbow; joint0 an unlimited hinge, joint1 a hinge limited to ±3.0 rad; every arm
//    joint armature 1 and damping 1; masses from the geoms (density 1000); two motors of gear
//    200 with ctrlrange [−1, 1]; RK4 with timestep 0.01 and frame_skip 2 (dt = 0.02); the target
//    a body on two slide joints (x, y; range ±0.27, no armature, no damping). No geom collides
//    (contype 0, as there); the arena's walls and floor are visual only and left out. Gravity
//    (−z) has no effect: every joint axis is along z or in the plane.
//  - Reset (reset_model): qpos = U(−0.1, 0.1)⁴ (the target's two values are then overwritten),
//    goal = U(−0.2, 0.2)² redrawn until ‖goal‖ < 0.2, qvel = U(−0.005, 0.005)⁴ with the target's
//    two set to 0; the draws in that order from Pcg64(SeedSequence(seed)), which is numpy's
//    PCG64 stream, so the start state is the one Gymnasium's reset(seed=seed) draws (init_qpos of
//    the arm is 0, the target's is overwritten; not checked against a Python run, which this
//    machine cannot make: no gymnasium or mujoco Python package).
//  - Observation (v5, 10 values; v4 had 11, with an always-zero z difference): cos θ1, cos θ2,
//    sin θ1, sin θ2, target x, target y, θ̇1, θ̇2, (fingertip − target) x, y; float32 here
//    (Gymnasium's are float64).
//  - Step: ctrl = the action clipped to ctrlrange (MuJoCo would clamp it too), two mj_step, then
//    reward = −w_d‖fingertip − target‖ − w_c Σ a² with w_d = w_c = 1 (v5's defaults), the
//    distance after the physics step (v5's fix: v4 took it before the step) and the control cost
//    on the action as given (as Gymnasium: squares of the unclipped values; batchirl's rollouts
//    clip a Gaussian draw to the Box before stepping, so there they agree). Never terminated;
//    truncated at 50 steps (max_episode_steps). reward_threshold −3.75.
//  - Not matched bit for bit: trajectories. Gymnasium runs its own reacher.xml under the Python
//    mujoco ≥ 2.3 (here 2.2.2 and our file), and reads the fingertip from data.xipos as mj_step
//    leaves it (computed inside the integration, not at the final qpos), where batchirl runs
//    mj_kinematics at the final state so that the observation's angles and its fingertip − target
//    describe one state. The statistics are what reacher_test.cc checks (random return, forward
//    kinematics, the start distribution).
// Actions: Box(−1, 1, (2,)); a wrong width, a Discrete action or a non-finite value is an Error.
// state() = qpos (θ1, θ2, target x, target y) then qvel (4 values): state_dim 8.
#pragma once

#include <array>
#include <optional>
#include <span>

#include "batchirl/env/env.h"

struct mjModel_;
struct mjData_;

namespace batchirl {

class Reacher final : public Env {
 public:
  static constexpr int kObsDim = 10;
  static constexpr int kStateDim = 8;  // nq = nv = 4
  static constexpr int kActDim = 2;
  static constexpr int kFrameSkip = 2;
  static constexpr int kMaxEpisodeSteps = 50;
  static constexpr double kTimestep = 0.01;
  static constexpr double kLink0 = 0.1;   // shoulder to elbow
  static constexpr double kLink1 = 0.11;  // elbow to fingertip
  static constexpr double kGoalRadius = 0.2;
  static constexpr double kRewardDistWeight = 1.0;
  static constexpr double kRewardControlWeight = 1.0;
  static constexpr double kThreshold = -3.75;

  static EnvSpec make_spec();
  explicit Reacher(EnvSpec spec);
  ~Reacher() override;
  Reacher(const Reacher&) = delete;
  Reacher& operator=(const Reacher&) = delete;

  const EnvSpec& spec() const override { return spec_; }
  void reset(uint64_t seed) override { reset(SeedSequence(seed)); }
  void reset(const SeedSequence& seed) override;
  void reset() override;
  using Env::step;
  StepResult step(ActionView action) override;
  std::span<const float> observation() const override { return obs_; }
  std::span<const double> state() const override { return state_; }
  void set_state(std::span<const double> state, int elapsed_steps = 0) override;
  int elapsed_steps() const override { return elapsed_; }

  // World x, y of the fingertip and of the target (MuJoCo's body positions at the current state).
  std::array<double, 2> fingertip() const;
  std::array<double, 2> target() const;

 private:
  // After qpos/qvel changed: kinematics, then state_ and obs_ from them.
  void refresh();

  EnvSpec spec_;
  mjData_* data_ = nullptr;
  int fingertip_body_ = -1, target_body_ = -1;
  std::optional<Pcg64> rng_;
  int elapsed_ = 0;
  std::array<double, kStateDim> state_{};
  std::array<float, kObsDim> obs_{};
};

}  // namespace batchirl
