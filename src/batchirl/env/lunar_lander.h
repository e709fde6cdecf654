// LunarLander-v3, discrete (Gymnasium's box2d/lunar_lander.py at commit 3f0476a8), simulated with
// Debian's Box2D 2.4.1 (libbox2d-dev; registered only in builds with BATCHIRL_WITH_BOX2D).
// What is matched, and how:
//  - Every constant: FPS 50, SCALE 30, main engine 13, side engines 0.6, initial push ±1000, the
//    lander polygon, legs (away 20, down 18, 2×8 half-extent boxes, spring torque 40, motor speed
//    ±0.3, limits [0.4, 0.9] and [−0.9, −0.4]), side engine height 14 / away 12, the main engine's
//    y location 4, viewport 600×400, and Step(1/50, 180, 60). Densities, frictions (0.2 where
//    Gymnasium leaves Box2D's default), restitution, collision category/mask bits, and the order
//    bodies, fixtures and joints are created in (Box2D's solver order follows it).
//  - The random draws, in Gymnasium's order from Pcg64(SeedSequence(seed)) (numpy's PCG64): 12
//    terrain heights U(0, H/2), the push's x then y U(−1000, 1000), and two dispersion draws
//    U(−1, 1)/SCALE at every step, the one reset() takes included. So terrain and push are the
//    ones Gymnasium draws for the same seed, exactly.
//  - Terrain: chunk heights with the helipad's five set to H/4, smoothed by 0.33·(h[i−1] + h[i] +
//    h[i+1]) with numpy's wrap-around h[−1] = h[11] at i = 0; a two-sided edge chain plus the
//    (0,0)–(W,0) floor edge. A new b2World at every reset (v3's fix for issue 728).
//  - Observation: v3's eight values ((x − W/2)/(W/2), (y − (helipad_y + LEG_DOWN/SCALE))/(H/2),
//    vx·(W/2)/FPS, vy·(H/2)/FPS, angle, 20·ω/FPS, two leg contacts), computed in float64 from
//    Box2D's float32 state, returned as float32. v3's observation Box (±2.5, ±10, ±2π, ±10, 0–1).
//  - Reward: the shaping difference (−100 distance, −100 speed, −100 |angle|, +10 per leg), less
//    0.3 for a main-engine frame and 0.03 for a side-engine frame; −100 on touching the ground
//    with the body or |x| ≥ 1, +100 once the lander sleeps (not awake), the later overriding.
//    Contacts come from a contact listener as Gymnasium's ContactDetector (BeginContact of the
//    body ends the game; legs set and clear their contact flags).
//  - reset() takes one step with action 0, as Gymnasium's reset does; the TimeLimit (1000) counts
//    only the caller's steps. reward_threshold 200.
//  - Left out: wind and turbulence (off by default in Gymnasium; not offered here), the
//    continuous variant, rendering. Particles are not simulated: Gymnasium creates them only when
//    rendering (v3), and they collide only with the ground, so they never touch the lander's
//    dynamics.
//  - Not matched bit for bit: trajectories. Gymnasium runs Box2D 2.3 through box2d-py, whose
//    contact and joint solvers differ from 2.4.1's in details (2.4 rewrote the revolute joint's
//    limit and motor solve). The same seed gives the same terrain and push, and trajectories agree
//    until the first contact to within float rounding; lunar_lander_test.cc checks the statistics
//    instead: Gymnasium's heuristic lander solves it (mean return above the 200 threshold; its own
//    test asks > 100 at seed 1), random play's return, free fall under gravity, the engines'
//    impulses, and the terminal rewards.
// state() (state_dim 33): the 11 smoothed terrain heights; the lander's x, y, angle, vx, vy, ω;
// the same six for each leg; the two contact flags, game_over, and the previous shaping.
// set_state rebuilds the world from them; Box2D's contact caches (warm-start impulses) and sleep
// timers are not part of the state, so a set state continues as a fresh world would, not as the
// original (differences of the order of the solver's tolerance).
#pragma once

#include <array>
#include <memory>
#include <span>

#include "batchirl/env/classic_control.h"

class b2World;
class b2Body;

namespace batchirl {

class LunarLander final : public ClassicControlEnv {
 public:
  static constexpr int kObsDim = 8;
  static constexpr int kChunks = 11;
  static constexpr int kStateDim = kChunks + 3 * 6 + 4;  // 33
  static constexpr int kMaxEpisodeSteps = 1000;
  static constexpr double kThreshold = 200.0;
  static constexpr double kFps = 50.0;
  static constexpr double kScale = 30.0;
  static constexpr double kMainEnginePower = 13.0;
  static constexpr double kSideEnginePower = 0.6;
  static constexpr double kInitialRandom = 1000.0;
  static constexpr double kLegAway = 20.0;
  static constexpr double kLegDown = 18.0;
  static constexpr double kLegW = 2.0, kLegH = 8.0;
  static constexpr double kLegSpringTorque = 40.0;
  static constexpr double kSideEngineHeight = 14.0;
  static constexpr double kSideEngineAway = 12.0;
  static constexpr double kMainEngineYLocation = 4.0;
  static constexpr double kViewportW = 600.0, kViewportH = 400.0;
  static constexpr double kGravity = -10.0;
  static constexpr double kW = kViewportW / kScale;  // 20
  static constexpr double kH = kViewportH / kScale;  // 13.33
  static constexpr double kHelipadY = kH / 4;

  static EnvSpec make_spec();
  explicit LunarLander(EnvSpec spec);
  ~LunarLander() override;
  LunarLander(const LunarLander&) = delete;
  LunarLander& operator=(const LunarLander&) = delete;

  std::span<const float> observation() const override { return obs_; }
  std::span<const double> state() const override { return state_; }

  // The x range of the helipad (flags) in world units, and the smoothed terrain heights.
  double helipad_x1() const { return chunk_x(kChunks / 2 - 1); }
  double helipad_x2() const { return chunk_x(kChunks / 2 + 1); }
  std::span<const double> terrain() const { return std::span(state_).first(kChunks); }
  bool game_over() const { return game_over_; }
  // Box2D's sleep flag of the lander body: false ends the episode with +100.
  bool lander_awake() const;
  // The lander's mass (Box2D's, from the polygon's area and density 5).
  double lander_mass() const;

  static double chunk_x(int i) { return kW / (kChunks - 1) * i; }

 private:
  struct Listener;

  void draw_start(Pcg64& rng) override;
  StepResult advance(int action) override;
  void assign_state(std::span<const double> state) override;
  // A new world with the terrain of smooth_y and the lander and legs at their start pose.
  void build_world(const std::array<double, kChunks>& smooth_y);
  // The physics of one step (engines, then Box2D's step) and the observation and reward after it.
  StepResult physics_step(int action);
  // state_ and obs_ from the bodies; returns the observation in float64 (the reward's input).
  std::array<double, kObsDim> observe();

  // The listener is declared first so that it outlives the world (members are destroyed in
  // reverse order), whatever the world's destructor calls.
  std::unique_ptr<Listener> listener_;
  std::unique_ptr<b2World> world_;
  b2Body* lander_ = nullptr;
  std::array<b2Body*, 2> legs_{};
  std::array<bool, 2> contact_{};
  bool game_over_ = false;
  double prev_shaping_ = 0.0;
  bool has_prev_shaping_ = false;
  std::array<double, kStateDim> state_{};
  std::array<float, kObsDim> obs_{};
};

// Gymnasium's heuristic lander (lunar_lander.py `heuristic`, discrete branch): a PD controller
// on the angle and the hover height. Gymnasium uses it to test the env and to demonstrate it.
int lunar_lander_heuristic(std::span<const float> obs);

}  // namespace batchirl
