// The registered Gymnasium ids (gymnasium/envs/__init__.py at 3f0476a8): entry point, TimeLimit
// and reward threshold, plus each env's observation Box and action space; and Sepsis-Sim-v2
// (env/sepsis_sim.h) and the HypercubeNav variants (env/hypercube_nav.h), which are not
// Gymnasium envs; Reacher-v5 (env/reacher.h, MuJoCo) in builds with BATCHIRL_WITH_MUJOCO;
// LunarLander-v3 (env/lunar_lander.h, Box2D) in builds with BATCHIRL_WITH_BOX2D.
#include <fmt/ranges.h>

#include <cmath>
#include <functional>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/env/acrobot.h"
#include "batchirl/env/cartpole.h"
#include "batchirl/env/env.h"
#include "batchirl/env/hypercube_nav.h"
#include "batchirl/env/mountain_car.h"
#if BATCHIRL_WITH_BOX2D
#include "batchirl/env/lunar_lander.h"
#endif
#if BATCHIRL_WITH_MUJOCO
#include "batchirl/env/reacher.h"
#endif
#include "batchirl/env/sepsis_sim.h"

namespace batchirl {
namespace {

struct Registration {
  EnvSpec spec;
  std::function<std::unique_ptr<Env>(EnvSpec)> make;
};

const std::vector<Registration>& registry() {
  static const std::vector<Registration> entries = [] {
    const float inf = std::numeric_limits<float>::infinity();
    auto cartpole = [&](std::string id, int steps, double threshold) {
      const float x = static_cast<float>(CartPole::kXThreshold * 2);
      const float th = static_cast<float>(CartPole::kThetaThreshold * 2);
      EnvSpec s{std::move(id),
                4,
                4,
                2,
                steps,
                threshold,
                {-x, -inf, -th, -inf},
                {x, inf, th, inf},
                ActionSpace::discrete(2)};
      return Registration{s, [](EnvSpec sp) { return std::make_unique<CartPole>(std::move(sp)); }};
    };
    std::vector<Registration> r;
    r.push_back(cartpole("CartPole-v0", 200, 195.0));
    r.push_back(cartpole("CartPole-v1", 500, 475.0));
    r.push_back(
        Registration{EnvSpec{"MountainCar-v0",
                             2,
                             2,
                             3,
                             200,
                             -110.0,
                             {static_cast<float>(MountainCar::kMinPosition),
                              static_cast<float>(-MountainCar::kMaxSpeed)},
                             {static_cast<float>(MountainCar::kMaxPosition),
                              static_cast<float>(MountainCar::kMaxSpeed)},
                             ActionSpace::discrete(3)},
                     [](EnvSpec sp) { return std::make_unique<MountainCar>(std::move(sp)); }});
    const float v1 = static_cast<float>(Acrobot::kMaxVel1);
    const float v2 = static_cast<float>(Acrobot::kMaxVel2);
    r.push_back(Registration{EnvSpec{"Acrobot-v1",
                                     6,
                                     4,
                                     3,
                                     500,
                                     -100.0,
                                     {-1, -1, -1, -1, -v1, -v2},
                                     {1, 1, 1, 1, v1, v2},
                                     ActionSpace::discrete(3)},
                             [](EnvSpec sp) { return std::make_unique<Acrobot>(std::move(sp)); }});
    // Not a Gymnasium env (Oberst & Sontag 2019, sim-v2 branch): observation = the 7 observed
    // levels, state = those plus diabetes; horizon 20 as in the paper; no "solved" threshold.
    r.push_back(
        Registration{EnvSpec{"Sepsis-Sim-v2",
                             sepsis::kObsDim,
                             sepsis::kStateDim,
                             sepsis::kNumActions,
                             sepsis::kHorizon,
                             0.0,
                             {0, 0, 0, 0, 0, 0, 0},
                             {2, 2, 1, 4, 1, 1, 1},
                             ActionSpace::discrete(sepsis::kNumActions)},
                     [](EnvSpec sp) { return std::make_unique<SepsisSim>(std::move(sp)); }});
    // The thesis's synthetic navigation task (§5.4.2, env/hypercube_nav.h): d ∈ {5, 50, 500},
    // observation noise δ ∈ {0.01, 1} at d = 50, and a near-constant nuisance vector at d = 5.
    auto hypercube = [](std::string id, HypercubeNavConfig c) {
      EnvSpec s = HypercubeNav::make_spec(std::move(id), c);
      return Registration{
          s, [c](EnvSpec sp) { return std::make_unique<HypercubeNav>(std::move(sp), c); }};
    };
    for (int d : {5, 50, 500})
      r.push_back(hypercube(fmt::format("HypercubeNav-d{}-v0", d), HypercubeNavConfig{.dim = d}));
    r.push_back(hypercube("HypercubeNav-d50-Noise0.01-v0",
                          HypercubeNavConfig{.dim = 50, .obs_noise = 0.01}));
    r.push_back(
        hypercube("HypercubeNav-d50-Noise1-v0", HypercubeNavConfig{.dim = 50, .obs_noise = 1.0}));
    r.push_back(
        hypercube("HypercubeNav-d5-Nuisance-v0", HypercubeNavConfig{.dim = 5, .nuisance_dim = 5}));
#if BATCHIRL_WITH_BOX2D
    // Box2D 2.4.1 (lunar_lander.h says what is matched).
    r.push_back(Registration{LunarLander::make_spec(), [](EnvSpec sp) {
                               return std::make_unique<LunarLander>(std::move(sp));
                             }});
#endif
#if BATCHIRL_WITH_MUJOCO
    // Box(-1, 1, (2,)) actions; MuJoCo 2.2.2 (reacher.h says what is matched).
    r.push_back(Registration{Reacher::make_spec(),
                             [](EnvSpec sp) { return std::make_unique<Reacher>(std::move(sp)); }});
#endif
    // num_actions and action_space are written side by side above; a slip fails here.
    for (Registration& reg : r) reg.spec.complete_action_space();
    return r;
  }();
  return entries;
}

const Registration& lookup(const std::string& id) {
  for (const auto& r : registry()) {
    if (r.spec.id == id) return r;
  }
  fail("unknown environment id '{}' (known: {})", id, fmt::join(env_ids(), ", "));
}

}  // namespace

void EnvSpec::set_action_space(ActionSpace space) {
  num_actions = space.n();
  action_space = std::move(space);
}

void EnvSpec::complete_action_space() {
  if (action_space == ActionSpace()) action_space = ActionSpace::discrete(num_actions);
  require(action_space.n() == num_actions,
          "{}: num_actions = {} disagrees with the action space {}", id, num_actions,
          action_space.describe());
}

std::unique_ptr<Env> make_env(const std::string& id) {
  const Registration& r = lookup(id);
  return r.make(r.spec);
}

std::vector<std::string> env_ids() {
  std::vector<std::string> ids;
  for (const auto& r : registry()) ids.push_back(r.spec.id);
  return ids;
}

EnvSpec env_spec(const std::string& id) { return lookup(id).spec; }

}  // namespace batchirl
