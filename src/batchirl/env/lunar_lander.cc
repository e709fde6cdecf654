#include "batchirl/env/lunar_lander.h"

#include <box2d/box2d.h>

#include <cmath>
#include <numbers>

#include "batchirl/core/error.h"

namespace batchirl {

// Gymnasium's ContactDetector: the body touching the ground ends the game; each leg's flag
// follows its contacts. Every fixture here collides only with the ground (mask 0x001), so any
// contact of a leg is a ground contact.
struct LunarLander::Listener final : b2ContactListener {
  explicit Listener(LunarLander& env) : env(env) {}
  void BeginContact(b2Contact* contact) override {
    b2Body* a = contact->GetFixtureA()->GetBody();
    b2Body* b = contact->GetFixtureB()->GetBody();
    if (a == env.lander_ || b == env.lander_) env.game_over_ = true;
    for (int i = 0; i < 2; ++i) {
      if (a == env.legs_[i] || b == env.legs_[i]) env.contact_[i] = true;
    }
  }
  void EndContact(b2Contact* contact) override {
    b2Body* a = contact->GetFixtureA()->GetBody();
    b2Body* b = contact->GetFixtureB()->GetBody();
    for (int i = 0; i < 2; ++i) {
      if (a == env.legs_[i] || b == env.legs_[i]) env.contact_[i] = false;
    }
  }
  LunarLander& env;
};

namespace {

b2Vec2 vec(double x, double y) { return b2Vec2(static_cast<float>(x), static_cast<float>(y)); }

}  // namespace

EnvSpec LunarLander::make_spec() {
  // v3's observation Box (issue 752 widened v2's).
  const float pi2 = static_cast<float>(2 * std::numbers::pi);
  EnvSpec s;
  s.id = "LunarLander-v3";
  s.obs_dim = kObsDim;
  s.state_dim = kStateDim;
  s.max_episode_steps = kMaxEpisodeSteps;
  s.reward_threshold = kThreshold;
  s.obs_low = {-2.5f, -2.5f, -10.f, -10.f, -pi2, -10.f, -0.f, -0.f};
  s.obs_high = {2.5f, 2.5f, 10.f, 10.f, pi2, 10.f, 1.f, 1.f};
  s.set_action_space(ActionSpace::discrete(4));
  return s;
}

LunarLander::LunarLander(EnvSpec spec) : ClassicControlEnv(std::move(spec)) {
  require(this->spec().num_actions == 4 && this->spec().obs_dim == kObsDim &&
              this->spec().state_dim == kStateDim,
          "{}: LunarLander needs Discrete(4), obs_dim {} and state_dim {}", this->spec().id,
          kObsDim, kStateDim);
}

LunarLander::~LunarLander() = default;

bool LunarLander::lander_awake() const { return lander_ != nullptr && lander_->IsAwake(); }

double LunarLander::lander_mass() const { return lander_ ? lander_->GetMass() : 0.0; }

void LunarLander::build_world(const std::array<double, kChunks>& smooth_y) {
  // The listener must outlive the world's last callback: the world goes first.
  world_.reset();
  listener_ = std::make_unique<Listener>(*this);
  world_ = std::make_unique<b2World>(vec(0, kGravity));
  world_->SetContactListener(listener_.get());
  for (int i = 0; i < kChunks; ++i) state_[i] = smooth_y[i];  // fixed until the next reset
  game_over_ = false;
  contact_ = {false, false};
  has_prev_shaping_ = false;

  // The moon: the floor edge (Box2D's default fixture: friction 0.2, density 0), then the terrain.
  b2BodyDef moon_def;
  b2Body* moon = world_->CreateBody(&moon_def);
  b2EdgeShape floor;
  floor.SetTwoSided(vec(0, 0), vec(kW, 0));
  b2FixtureDef floor_fixture;
  floor_fixture.shape = &floor;
  moon->CreateFixture(&floor_fixture);
  for (int i = 0; i < kChunks - 1; ++i) {
    b2EdgeShape edge;
    edge.SetTwoSided(vec(chunk_x(i), smooth_y[i]), vec(chunk_x(i + 1), smooth_y[i + 1]));
    b2FixtureDef f;
    f.shape = &edge;
    f.density = 0.0f;
    f.friction = 0.1f;
    moon->CreateFixture(&f);
  }

  const double initial_x = kViewportW / kScale / 2;
  const double initial_y = kViewportH / kScale;
  b2BodyDef lander_def;
  lander_def.type = b2_dynamicBody;
  lander_def.position = vec(initial_x, initial_y);
  lander_def.angle = 0.0f;
  lander_ = world_->CreateBody(&lander_def);
  static constexpr std::array<std::array<double, 2>, 6> kPoly = {
      {{-14, +17}, {-17, 0}, {-17, -10}, {+17, -10}, {+17, 0}, {+14, +17}}};
  std::array<b2Vec2, 6> vertices;
  for (size_t i = 0; i < kPoly.size(); ++i) {
    vertices[i] = vec(kPoly[i][0] / kScale, kPoly[i][1] / kScale);
  }
  b2PolygonShape hull;
  hull.Set(vertices.data(), static_cast<int32>(vertices.size()));
  b2FixtureDef hull_fixture;
  hull_fixture.shape = &hull;
  hull_fixture.density = 5.0f;
  hull_fixture.friction = 0.1f;
  hull_fixture.filter.categoryBits = 0x0010;
  hull_fixture.filter.maskBits = 0x001;
  hull_fixture.restitution = 0.0f;
  lander_->CreateFixture(&hull_fixture);

  for (int k = 0; k < 2; ++k) {
    const int i = k == 0 ? -1 : +1;
    b2BodyDef leg_def;
    leg_def.type = b2_dynamicBody;
    leg_def.position = vec(initial_x - i * kLegAway / kScale, initial_y);
    leg_def.angle = static_cast<float>(i * 0.05);
    b2Body* leg = world_->CreateBody(&leg_def);
    b2PolygonShape box;
    box.SetAsBox(static_cast<float>(kLegW / kScale), static_cast<float>(kLegH / kScale));
    b2FixtureDef leg_fixture;
    leg_fixture.shape = &box;
    leg_fixture.density = 1.0f;
    leg_fixture.restitution = 0.0f;
    leg_fixture.filter.categoryBits = 0x0020;
    leg_fixture.filter.maskBits = 0x001;
    leg->CreateFixture(&leg_fixture);
    b2RevoluteJointDef rjd;
    rjd.bodyA = lander_;
    rjd.bodyB = leg;
    rjd.localAnchorA = vec(0, 0);
    rjd.localAnchorB = vec(i * kLegAway / kScale, kLegDown / kScale);
    rjd.enableMotor = true;
    rjd.enableLimit = true;
    rjd.maxMotorTorque = static_cast<float>(kLegSpringTorque);
    rjd.motorSpeed = static_cast<float>(+0.3 * i);
    if (i == -1) {
      rjd.lowerAngle = static_cast<float>(+0.9 - 0.5);
      rjd.upperAngle = +0.9f;
    } else {
      rjd.lowerAngle = -0.9f;
      rjd.upperAngle = static_cast<float>(-0.9 + 0.5);
    }
    world_->CreateJoint(&rjd);
    legs_[k] = leg;
  }
}

void LunarLander::draw_start(Pcg64& rng) {
  std::array<double, kChunks + 1> height;
  for (double& h : height) h = rng.uniform(0, kH / 2);
  for (int i = kChunks / 2 - 2; i <= kChunks / 2 + 2; ++i) height[i] = kHelipadY;
  std::array<double, kChunks> smooth_y;
  for (int i = 0; i < kChunks; ++i) {
    // numpy's height[-1] is its last element.
    const double before = i == 0 ? height[kChunks] : height[i - 1];
    smooth_y[i] = 0.33 * (before + height[i + 0] + height[i + 1]);
  }
  build_world(smooth_y);
  const double fx = rng.uniform(-kInitialRandom, kInitialRandom);
  const double fy = rng.uniform(-kInitialRandom, kInitialRandom);
  lander_->ApplyForceToCenter(vec(fx, fy), true);
  physics_step(0);  // Gymnasium's reset returns step(0)'s observation
}

StepResult LunarLander::advance(int action) { return physics_step(action); }

StepResult LunarLander::physics_step(int action) {
  require(world_ != nullptr, "{}: step before reset", spec().id);
  Pcg64& gen = rng();
  const double angle = lander_->GetAngle();
  const double tip0 = std::sin(angle), tip1 = std::cos(angle);
  const double side0 = -tip1, side1 = tip0;
  const double d0 = gen.uniform(-1.0, +1.0) / kScale;
  const double d1 = gen.uniform(-1.0, +1.0) / kScale;

  double m_power = 0.0;
  if (action == 2) {
    m_power = 1.0;
    const double ox = tip0 * (kMainEngineYLocation / kScale + 2 * d0) + side0 * d1;
    const double oy = -tip1 * (kMainEngineYLocation / kScale + 2 * d0) - side1 * d1;
    const b2Vec2 pos = lander_->GetPosition();
    const b2Vec2 at = vec(pos.x + ox, pos.y + oy);
    lander_->ApplyLinearImpulse(
        vec(-ox * kMainEnginePower * m_power, -oy * kMainEnginePower * m_power), at, true);
  }
  double s_power = 0.0;
  if (action == 1 || action == 3) {
    const double direction = action - 2;
    s_power = 1.0;
    const double ox = tip0 * d0 + side0 * (3 * d1 + direction * kSideEngineAway / kScale);
    const double oy = -tip1 * d0 - side1 * (3 * d1 + direction * kSideEngineAway / kScale);
    const b2Vec2 pos = lander_->GetPosition();
    // Gymnasium's 17 where SIDE_ENGINE_HEIGHT (14) was meant: the orientation-dependent torque
    // its notes describe.
    const b2Vec2 at =
        vec(pos.x + ox - tip0 * 17 / kScale, pos.y + oy + tip1 * kSideEngineHeight / kScale);
    lander_->ApplyLinearImpulse(
        vec(-ox * kSideEnginePower * s_power, -oy * kSideEnginePower * s_power), at, true);
  }

  world_->Step(static_cast<float>(1.0 / kFps), 6 * 30, 2 * 30);
  const std::array<double, kObsDim> o = observe();

  StepResult r;
  const double shaping = -100 * std::sqrt(o[0] * o[0] + o[1] * o[1]) -
                         100 * std::sqrt(o[2] * o[2] + o[3] * o[3]) - 100 * std::abs(o[4]) +
                         10 * o[6] + 10 * o[7];
  if (has_prev_shaping_) r.reward = shaping - prev_shaping_;
  prev_shaping_ = shaping;
  has_prev_shaping_ = true;
  r.reward -= m_power * 0.30;
  r.reward -= s_power * 0.03;
  if (game_over_ || std::abs(o[0]) >= 1.0) {
    r.terminated = true;
    r.reward = -100;
  }
  if (!lander_->IsAwake()) {
    r.terminated = true;
    r.reward = +100;
  }
  state_[kStateDim - 1] = prev_shaping_;
  return r;
}

std::array<double, LunarLander::kObsDim> LunarLander::observe() {
  int k = kChunks;
  for (b2Body* body : {lander_, legs_[0], legs_[1]}) {
    const b2Vec2 p = body->GetPosition();
    const b2Vec2 v = body->GetLinearVelocity();
    state_[k++] = p.x;
    state_[k++] = p.y;
    state_[k++] = body->GetAngle();
    state_[k++] = v.x;
    state_[k++] = v.y;
    state_[k++] = body->GetAngularVelocity();
  }
  state_[k++] = contact_[0] ? 1.0 : 0.0;
  state_[k++] = contact_[1] ? 1.0 : 0.0;
  state_[k++] = game_over_ ? 1.0 : 0.0;
  state_[k] = prev_shaping_;
  // Gymnasium's state list: float64 arithmetic on Box2D's float32 values.
  const b2Vec2 pos = lander_->GetPosition();
  const b2Vec2 vel = lander_->GetLinearVelocity();
  const std::array<double, kObsDim> o = {
      (pos.x - kViewportW / kScale / 2) / (kViewportW / kScale / 2),
      (pos.y - (kHelipadY + kLegDown / kScale)) / (kViewportH / kScale / 2),
      vel.x * (kViewportW / kScale / 2) / kFps,
      vel.y * (kViewportH / kScale / 2) / kFps,
      static_cast<double>(lander_->GetAngle()),
      20.0 * lander_->GetAngularVelocity() / kFps,
      contact_[0] ? 1.0 : 0.0,
      contact_[1] ? 1.0 : 0.0};
  for (int i = 0; i < kObsDim; ++i) obs_[i] = static_cast<float>(o[i]);
  return o;
}

void LunarLander::assign_state(std::span<const double> state) {
  for (double v : state)
    require(std::isfinite(v), "{}: set_state got a non-finite value", spec().id);
  std::array<double, kChunks> smooth_y;
  for (int i = 0; i < kChunks; ++i) smooth_y[i] = state[i];
  build_world(smooth_y);
  int k = kChunks;
  for (b2Body* body : {lander_, legs_[0], legs_[1]}) {
    const double x = state[k], y = state[k + 1], a = state[k + 2];
    body->SetTransform(vec(x, y), static_cast<float>(a));
    body->SetLinearVelocity(vec(state[k + 3], state[k + 4]));
    body->SetAngularVelocity(static_cast<float>(state[k + 5]));
    k += 6;
  }
  contact_ = {state[k] != 0.0, state[k + 1] != 0.0};
  game_over_ = state[k + 2] != 0.0;
  prev_shaping_ = state[k + 3];
  has_prev_shaping_ = true;
  observe();
}

int lunar_lander_heuristic(std::span<const float> obs) {
  require(obs.size() == LunarLander::kObsDim, "lunar_lander_heuristic: needs 8 values, got {}",
          obs.size());
  const double s0 = obs[0], s1 = obs[1], s2 = obs[2], s3 = obs[3], s4 = obs[4], s5 = obs[5];
  double angle_targ = s0 * 0.5 + s2 * 1.0;  // point towards the centre
  if (angle_targ > 0.4) angle_targ = 0.4;
  if (angle_targ < -0.4) angle_targ = -0.4;
  const double hover_targ = 0.55 * std::abs(s0);
  double angle_todo = (angle_targ - s4) * 0.5 - s5 * 1.0;
  double hover_todo = (hover_targ - s1) * 0.5 - s3 * 0.5;
  if (obs[6] != 0.0f || obs[7] != 0.0f) {  // legs down: only slow the fall
    angle_todo = 0;
    hover_todo = -s3 * 0.5;
  }
  if (hover_todo > std::abs(angle_todo) && hover_todo > 0.05) return 2;
  if (angle_todo < -0.05) return 3;
  if (angle_todo > +0.05) return 1;
  return 0;
}

}  // namespace batchirl
