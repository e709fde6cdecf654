// Sepsis-Sim-v2: the Oberst & Sontag (2019) sepsis simulator as on the sim-v2 branch of
// clinicalml/gumbel-max-scm (sepsisSimDiabetes/), re-implemented from its rules (notes §3b, with
// the "corrections from reading the sim-v2 code"): seven categorical vitals and treatment flags, a
// hidden diabetes flag, 8 treatment combinations, +1 at discharge, -1 at death, 20 steps.
//
// Observation (float32, 7 values): the integer levels hr, sbp, o2, glucose, abx, vaso, vent, in
// the simulator's own variable order; diabetes is not observed (that is the point of the study).
// Levels rather than one-hot because every learner here z-scores its inputs and the levels are
// ordinal (low < normal < high). State (float64, 8 values): the same seven plus diabetes.
//
// Randomness: the env's Pcg64 (reset(seed) as every env), one uniform draw per Bernoulli or
// categorical choice in the order the Python code draws them; not numpy's stream (the original
// uses numpy's legacy global MT19937), so episodes are reproducible but not the original's.
#pragma once

#include <array>
#include <string>

#include "batchirl/env/classic_control.h"

namespace batchirl {
namespace sepsis {

constexpr int kNumObsStates = 720;    // 3·3·2·5·2·2·2
constexpr int kNumFullStates = 1440;  // × diabetes
constexpr int kNumActions = 8;
constexpr int kHorizon = 20;  // the paper's max_num_steps
constexpr int kObsDim = 7;
constexpr int kStateDim = 8;

// One patient. Levels: hr, sbp 0 low / 1 normal / 2 high; o2 0 low / 1 normal; glucose 0..4
// (2 normal); abx, vaso, vent, diabetic 0/1.
struct Patient {
  int hr = 1, sbp = 1, o2 = 1, glucose = 2;
  int abx = 0, vaso = 0, vent = 0;
  int diabetic = 0;

  bool operator==(const Patient&) const = default;
};

// The number of levels of each of the 8 state values, in state() order.
constexpr std::array<int, kStateDim> kLevels = {3, 3, 2, 5, 2, 2, 2, 2};

// The simulator's indexing (State.get_state_idx): obs = hr·240 + sbp·80 + o2·40 + glucose·8 +
// abx·4 + vaso·2 + vent; full = diabetic·720 + obs.
int obs_index(const Patient& p);
int full_index(const Patient& p);
Patient patient_from_full_index(int full);
// Diabetes 0; the vitals and flags of an observation index.
Patient patient_from_obs_index(int obs);

// Actions are 4·abx + 2·vent + vaso (Action.get_action_idx): note the flags' order differs from
// the state index's abx·4 + vaso·2 + vent.
constexpr int action_abx(int a) { return (a >> 2) & 1; }
constexpr int action_vent(int a) { return (a >> 1) & 1; }
constexpr int action_vaso(int a) { return a & 1; }

// Vitals off their normal level: hr ≠ 1, sbp ≠ 1, o2 ≠ 1, glucose ≠ 2.
int num_abnormal(const Patient& p);
// calculateReward on the state after a step: -1 (death) with ≥ 3 abnormal vitals, +1 (discharge)
// with none abnormal and no treatment on, else 0. Nonzero means the episode ends.
double reward(const Patient& p);
inline bool is_terminal(const Patient& p) { return reward(p) != 0.0; }

// Start-state prior (generate_random_state), before rejecting terminal states: diabetes
// Bernoulli(0.2); hr, sbp [.25, .5, .25]; o2 [.2, .8]; glucose [.05, .15, .6, .15, .05] without
// diabetes, [.01, .05, .15, .6, .19] with; treatments off.
constexpr double kPDiabetes = 0.2;
constexpr std::array<double, 3> kHrPrior = {0.25, 0.5, 0.25};
constexpr std::array<double, 3> kSbpPrior = {0.25, 0.5, 0.25};
constexpr std::array<double, 2> kO2Prior = {0.2, 0.8};
constexpr std::array<double, 5> kGlucosePrior = {0.05, 0.15, 0.6, 0.15, 0.05};
constexpr std::array<double, 5> kGlucosePriorDiabetic = {0.01, 0.05, 0.15, 0.6, 0.19};

// One draw of the prior (no rejection).
Patient draw_prior(Pcg64& rng);
// One step of MDP.transition(action) on p, drawing from rng: antibiotics, ventilation,
// vasopressors, then fluctuations of the vitals none of those froze. After it the treatment flags
// equal the action.
void sample_transition(Patient& p, int action, Pcg64& rng);

}  // namespace sepsis

class SepsisSim final : public ClassicControlEnv {
 public:
  // spec: env_spec("Sepsis-Sim-v2").
  explicit SepsisSim(EnvSpec spec);

  std::span<const float> observation() const override { return obs_; }
  std::span<const double> state() const override { return state_; }
  const sepsis::Patient& patient() const { return patient_; }

 private:
  // The whole state, diabetes included, is redrawn while it is terminal (get_new_state), so the
  // start population is not exactly 20% diabetic.
  void draw_start(Pcg64& rng) override;
  // The reward of the state reached; terminated when it is nonzero. Stepping on after termination
  // continues the rules (the Python MDP would too) and pays by the same rule.
  StepResult advance(int action) override;
  // Error naming the value unless each is an integer level in range.
  void assign_state(std::span<const double> state) override;
  void sync();

  sepsis::Patient patient_;
  std::array<double, sepsis::kStateDim> state_{};
  std::array<float, sepsis::kObsDim> obs_{};
};

}  // namespace batchirl
