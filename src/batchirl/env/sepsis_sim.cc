#include "batchirl/env/sepsis_sim.h"

#include <algorithm>
#include <cmath>
#include <span>

#include "batchirl/core/error.h"

namespace batchirl {
namespace sepsis {

int obs_index(const Patient& p) {
  return p.hr * 240 + p.sbp * 80 + p.o2 * 40 + p.glucose * 8 + p.abx * 4 + p.vaso * 2 + p.vent;
}

int full_index(const Patient& p) { return p.diabetic * kNumObsStates + obs_index(p); }

Patient patient_from_obs_index(int obs) {
  Patient p;
  p.hr = obs / 240;
  p.sbp = obs / 80 % 3;
  p.o2 = obs / 40 % 2;
  p.glucose = obs / 8 % 5;
  p.abx = obs / 4 % 2;
  p.vaso = obs / 2 % 2;
  p.vent = obs % 2;
  p.diabetic = 0;
  return p;
}

Patient patient_from_full_index(int full) {
  Patient p = patient_from_obs_index(full % kNumObsStates);
  p.diabetic = full / kNumObsStates;
  return p;
}

int num_abnormal(const Patient& p) {
  return (p.hr != 1) + (p.sbp != 1) + (p.o2 != 1) + (p.glucose != 2);
}

double reward(const Patient& p) {
  const int abnormal = num_abnormal(p);
  if (abnormal >= 3) return -1.0;
  if (abnormal == 0 && p.abx == 0 && p.vaso == 0 && p.vent == 0) return 1.0;
  return 0.0;
}

namespace {

// Inverse CDF on one uniform draw (np.random.choice's rule; its stream is not reproduced).
template <std::size_t N>
int draw_categorical(const std::array<double, N>& probs, Pcg64& rng) {
  const double u = rng.uniform();
  double cdf = 0.0;
  for (std::size_t i = 0; i + 1 < N; ++i) {
    cdf += probs[i];
    if (u < cdf) return static_cast<int>(i);
  }
  return static_cast<int>(N - 1);
}

}  // namespace

Patient draw_prior(Pcg64& rng) {
  Patient p;
  p.diabetic = rng.uniform() < kPDiabetes ? 1 : 0;
  p.hr = draw_categorical(kHrPrior, rng);
  p.sbp = draw_categorical(kSbpPrior, rng);
  p.o2 = draw_categorical(kO2Prior, rng);
  p.glucose = draw_categorical(p.diabetic ? kGlucosePriorDiabetic : kGlucosePrior, rng);
  p.abx = p.vaso = p.vent = 0;
  return p;
}

void sample_transition(Patient& p, int action, Pcg64& rng) {
  auto chance = [&](double prob) { return rng.uniform() < prob; };
  bool hr_moves = true, sbp_moves = true, o2_moves = true, glucose_moves = true;

  // Antibiotics: given, a high hr / sbp returns to normal w.p. .5 each; just stopped, a normal
  // one goes high w.p. .1 each. Either way hr and sbp do not fluctuate this step.
  if (action_abx(action)) {
    if (p.hr == 2 && chance(0.5)) p.hr = 1;
    if (p.sbp == 2 && chance(0.5)) p.sbp = 1;
    hr_moves = sbp_moves = false;
  } else if (p.abx == 1) {
    if (p.hr == 1 && chance(0.1)) p.hr = 2;
    if (p.sbp == 1 && chance(0.1)) p.sbp = 2;
    hr_moves = sbp_moves = false;
  }
  p.abx = action_abx(action);

  // Ventilation: given, low o2 becomes normal w.p. .7; just stopped, normal falls w.p. .1.
  if (action_vent(action)) {
    if (p.o2 == 0 && chance(0.7)) p.o2 = 1;
    o2_moves = false;
  } else if (p.vent == 1) {
    if (p.o2 == 1 && chance(0.1)) p.o2 = 0;
    o2_moves = false;
  }
  p.vent = action_vent(action);

  // Vasopressors: given, sbp rises (non-diabetic: one level w.p. .7; diabetic: normal → high .9,
  // low → normal .5 or → high .4) and a diabetic's glucose rises one level w.p. .5; sbp and
  // glucose do not fluctuate. Just stopped: sbp falls one level w.p. .1 (.05 diabetic) and does
  // not fluctuate.
  if (action_vaso(action)) {
    if (!p.diabetic) {
      if (chance(0.7)) p.sbp = std::min(2, p.sbp + 1);
    } else {
      if (p.sbp == 1) {
        if (chance(0.9)) p.sbp = 2;
      } else if (p.sbp == 0) {
        const double u = rng.uniform();
        if (u < 0.5) {
          p.sbp = 1;
        } else if (u < 0.9) {
          p.sbp = 2;
        }
      }
      if (chance(0.5)) p.glucose = std::min(4, p.glucose + 1);
    }
    sbp_moves = glucose_moves = false;
  } else if (p.vaso == 1) {
    if (chance(p.diabetic ? 0.05 : 0.1)) p.sbp = std::max(0, p.sbp - 1);
    sbp_moves = false;
  }
  p.vaso = action_vaso(action);

  // Fluctuations: each vital left free moves down / up one level (clamped) w.p. .1 each; a
  // diabetic's glucose w.p. .3 each.
  auto fluctuate = [&](int& level, int top, double each_way) {
    const double u = rng.uniform();
    if (u < each_way) {
      level = std::max(0, level - 1);
    } else if (u < 2 * each_way) {
      level = std::min(top, level + 1);
    }
  };
  if (hr_moves) fluctuate(p.hr, 2, 0.1);
  if (sbp_moves) fluctuate(p.sbp, 2, 0.1);
  if (o2_moves) fluctuate(p.o2, 1, 0.1);
  if (glucose_moves) fluctuate(p.glucose, 4, p.diabetic ? 0.3 : 0.1);
}

}  // namespace sepsis

SepsisSim::SepsisSim(EnvSpec spec) : ClassicControlEnv(std::move(spec)) {
  // Until the first reset: a patient with high heart rate, otherwise normal, no diabetes (not
  // terminal, so stepping before a reset is defined).
  patient_.hr = 2;
  sync();
}

void SepsisSim::draw_start(Pcg64& rng) {
  do {
    patient_ = sepsis::draw_prior(rng);
  } while (sepsis::is_terminal(patient_));
  sync();
}

StepResult SepsisSim::advance(int action) {
  sepsis::sample_transition(patient_, action, rng());
  sync();
  StepResult result;
  result.reward = sepsis::reward(patient_);
  result.terminated = result.reward != 0.0;
  return result;
}

void SepsisSim::assign_state(std::span<const double> state) {
  static constexpr const char* kNames[sepsis::kStateDim] = {"hr",  "sbp",  "o2",   "glucose",
                                                            "abx", "vaso", "vent", "diabetic"};
  int levels[sepsis::kStateDim];
  for (int i = 0; i < sepsis::kStateDim; ++i) {
    const double v = state[i];
    require(v == std::floor(v) && v >= 0 && v < sepsis::kLevels[i],
            "{}: set_state: {} = {} is not a level in 0..{}", spec().id, kNames[i], v,
            sepsis::kLevels[i] - 1);
    levels[i] = static_cast<int>(v);
  }
  patient_ = {levels[0], levels[1], levels[2], levels[3],
              levels[4], levels[5], levels[6], levels[7]};
  sync();
}

void SepsisSim::sync() {
  const sepsis::Patient& p = patient_;
  state_ = {static_cast<double>(p.hr),   static_cast<double>(p.sbp),
            static_cast<double>(p.o2),   static_cast<double>(p.glucose),
            static_cast<double>(p.abx),  static_cast<double>(p.vaso),
            static_cast<double>(p.vent), static_cast<double>(p.diabetic)};
  for (int i = 0; i < sepsis::kObsDim; ++i) obs_[i] = static_cast<float>(state_[i]);
}

}  // namespace batchirl
