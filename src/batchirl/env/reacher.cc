#include "batchirl/env/reacher.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string_view>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

// The model (see reacher.h for where each number comes from). Body "fingertip" sits 0.11 from
// the elbow; the target's slide joints start at 0, so its qpos is its world x, y.
constexpr std::string_view kReacherXml = R"(<mujoco model="batchirl-reacher">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <joint limited="true" armature="1" damping="1"/>
    <geom contype="0" conaffinity="0" density="1000"/>
  </default>
  <worldbody>
    <body name="body0" pos="0 0 0.01">
      <joint name="joint0" type="hinge" axis="0 0 1" pos="0 0 0" limited="false"/>
      <geom name="link0" type="capsule" fromto="0 0 0 0.1 0 0" size="0.01"/>
      <body name="body1" pos="0.1 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0" range="-3.0 3.0"/>
        <geom name="link1" type="capsule" fromto="0 0 0 0.1 0 0" size="0.01"/>
        <body name="fingertip" pos="0.11 0 0">
          <geom name="fingertip" type="sphere" pos="0 0 0" size="0.01"/>
        </body>
      </body>
    </body>
    <body name="target" pos="0 0 0.01">
      <joint name="target_x" type="slide" axis="1 0 0" pos="0 0 0" range="-0.27 0.27"
             armature="0" damping="0" stiffness="0"/>
      <joint name="target_y" type="slide" axis="0 1 0" pos="0 0 0" range="-0.27 0.27"
             armature="0" damping="0" stiffness="0"/>
      <geom name="target" type="sphere" pos="0 0 0" size="0.009"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="joint0" gear="200" ctrllimited="true" ctrlrange="-1 1"/>
    <motor joint="joint1" gear="200" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
)";

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

// Compiled once per process from the embedded XML; read-only afterwards, so every Reacher (in
// any thread) steps its own mjData on it.
const mjModel& reacher_model() {
  static const std::unique_ptr<mjModel, ModelDeleter> model = [] {
    std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
    mj_defaultVFS(vfs.get());
    const char* name = "batchirl-reacher.xml";
    const int size = static_cast<int>(kReacherXml.size());
    require(mj_makeEmptyFileVFS(vfs.get(), name, size) == 0,
            "Reacher-v5: MuJoCo could not make its in-memory model file");
    const int i = mj_findFileVFS(vfs.get(), name);
    require(i >= 0, "Reacher-v5: MuJoCo lost its in-memory model file");
    std::memcpy(vfs->filedata[i], kReacherXml.data(), kReacherXml.size());
    char error[1000] = "";
    mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
    require(m != nullptr, "Reacher-v5: MuJoCo {} rejected the embedded model: {}",
            mj_versionString(), error);
    return std::unique_ptr<mjModel, ModelDeleter>(m);
  }();
  return *model;
}

}  // namespace

EnvSpec Reacher::make_spec() {
  EnvSpec s;
  s.id = "Reacher-v5";
  s.obs_dim = kObsDim;
  s.state_dim = kStateDim;
  s.max_episode_steps = kMaxEpisodeSteps;
  s.reward_threshold = kThreshold;
  const float inf = std::numeric_limits<float>::infinity();
  s.obs_low.assign(kObsDim, -inf);
  s.obs_high.assign(kObsDim, inf);
  s.set_action_space(ActionSpace::box(kActDim, -1.0f, 1.0f));
  return s;
}

Reacher::Reacher(EnvSpec spec) : spec_(std::move(spec)) {
  require(spec_.action_space.is_box() && spec_.action_space.dim() == kActDim &&
              spec_.obs_dim == kObsDim && spec_.state_dim == kStateDim,
          "{}: not a Reacher spec ({} obs, actions {})", spec_.id, spec_.obs_dim,
          spec_.action_space.describe());
  const mjModel& m = reacher_model();
  require(m.nq == 4 && m.nv == 4 && m.nu == kActDim, "{}: the embedded model has nq {}, nu {}",
          spec_.id, m.nq, m.nu);
  data_ = mj_makeData(&m);
  require(data_ != nullptr, "{}: MuJoCo could not allocate its data", spec_.id);
  fingertip_body_ = mj_name2id(&m, mjOBJ_BODY, "fingertip");
  target_body_ = mj_name2id(&m, mjOBJ_BODY, "target");
  // No draws before the first reset, so that reset() and reset(0) start alike.
  refresh();
}

Reacher::~Reacher() { mj_deleteData(data_); }

void Reacher::reset(const SeedSequence& seed) {
  rng_.emplace(seed);
  reset();
}

void Reacher::reset() {
  // Gymnasium draws OS entropy when never seeded; batchirl stays reproducible instead.
  if (!rng_) rng_.emplace(uint64_t{0});
  Pcg64& r = *rng_;
  const mjModel& m = reacher_model();
  mj_resetData(&m, data_);
  double qpos[4], qvel[4];
  for (double& q : qpos) q = r.uniform(-0.1, 0.1);
  double gx, gy;
  do {
    gx = r.uniform(-kGoalRadius, kGoalRadius);
    gy = r.uniform(-kGoalRadius, kGoalRadius);
  } while (!(std::sqrt(gx * gx + gy * gy) < kGoalRadius));
  qpos[2] = gx;
  qpos[3] = gy;
  for (double& v : qvel) v = r.uniform(-0.005, 0.005);
  qvel[2] = qvel[3] = 0.0;
  std::copy(qpos, qpos + 4, data_->qpos);
  std::copy(qvel, qvel + 4, data_->qvel);
  elapsed_ = 0;
  // Gymnasium's set_state runs mj_forward; the observation needs only the kinematics.
  refresh();
}

StepResult Reacher::step(ActionView action) {
  const std::span<const float> a = action.values();
  bool finite = !action.is_discrete() && a.size() == static_cast<std::size_t>(kActDim);
  for (std::size_t j = 0; finite && j < a.size(); ++j) finite = std::isfinite(a[j]);
  if (!finite) [[unlikely]] {
    fail("{}: action {} is not {} finite values (the action space is {})", spec_.id,
         action.describe(), kActDim, spec_.action_space.describe());
  }
  const mjModel& m = reacher_model();
  double ctrl_cost = 0.0;
  for (int j = 0; j < kActDim; ++j) {
    const double v = a[j];
    ctrl_cost += v * v;
    data_->ctrl[j] = std::clamp(v, m.actuator_ctrlrange[2 * j], m.actuator_ctrlrange[2 * j + 1]);
  }
  for (int k = 0; k < kFrameSkip; ++k) mj_step(&m, data_);
  refresh();
  const auto f = fingertip();
  const auto g = target();
  const double dx = f[0] - g[0], dy = f[1] - g[1];
  ++elapsed_;
  StepResult result;
  result.reward =
      -kRewardDistWeight * std::sqrt(dx * dx + dy * dy) - kRewardControlWeight * ctrl_cost;
  result.truncated = elapsed_ >= kMaxEpisodeSteps;
  return result;
}

void Reacher::set_state(std::span<const double> state, int elapsed_steps) {
  require(static_cast<int>(state.size()) == kStateDim, "{}: set_state got {} values, need {}",
          spec_.id, state.size(), kStateDim);
  require(elapsed_steps >= 0, "{}: set_state: elapsed_steps {} is negative", spec_.id,
          elapsed_steps);
  for (double v : state)
    require(std::isfinite(v), "{}: set_state: value {} is not finite", spec_.id, v);
  mj_resetData(&reacher_model(), data_);
  std::copy(state.begin(), state.begin() + 4, data_->qpos);
  std::copy(state.begin() + 4, state.end(), data_->qvel);
  elapsed_ = elapsed_steps;
  refresh();
}

std::array<double, 2> Reacher::fingertip() const {
  const double* p = data_->xipos + 3 * fingertip_body_;
  return {p[0], p[1]};
}

std::array<double, 2> Reacher::target() const {
  const double* p = data_->xipos + 3 * target_body_;
  return {p[0], p[1]};
}

void Reacher::refresh() {
  mj_kinematics(&reacher_model(), data_);
  for (int i = 0; i < 4; ++i) {
    state_[i] = data_->qpos[i];
    state_[4 + i] = data_->qvel[i];
  }
  const double t1 = data_->qpos[0], t2 = data_->qpos[1];
  const auto f = fingertip();
  const auto g = target();
  const double values[kObsDim] = {std::cos(t1),   std::cos(t2),   std::sin(t1),   std::sin(t2),
                                  data_->qpos[2], data_->qpos[3], data_->qvel[0], data_->qvel[1],
                                  f[0] - g[0],    f[1] - g[1]};
  for (int i = 0; i < kObsDim; ++i) obs_[i] = static_cast<float>(values[i]);
}

}  // namespace batchirl
