// Reader for the MIMIC-III sepsis cohort as microsoft/mimic_sepsis writes it
// (sepsis_cohort.py: sepsis_final_data_withTimes.csv, and with --process_raw
// sepsis_final_data_RAW_withTimes.csv). The cohort needs PhysioNet credentialed access, so users
// bring their own file; tests use the synthetic file of scripts/make-synthetic-mimic.py.
//
// The file: one row per 4-hour window of one ICU stay, 54 columns (any order accepted, none
// missing, none extra, none repeated):
//   traj, step                                  trajectory id (cumsum(bloc == 1)), 0..len-1
//   m:presumed_onset, m:charttime, m:icustayid  meta data (checked as numbers, not observed)
//   47 o: features                              kMimicSepsisFeatures below, in file order
//   a:action                                    (fluid bin)·5 + (vasopressor bin), in 0..24;
//                                               bin 0 = none, 1..4 = quartiles of nonzero doses
//   r:reward                                    0, except ±1 on the last row of each trajectory
//                                               (+1 survived, −1 died within 48 h of ICU out)
//
// The mapping to a Dataset (one episode per trajectory, so every split is by patient):
// * Episodes are the trajectories in file order (episode e = the file's e-th `traj`, its value in
//   MimicSepsisCohort::traj_ids[e]); transitions in `step` order.
// * task vaso5 (the thesis, §4.5.3): action = a:action % 5, the vasopressor bin (5 actions);
//   observation = the 47 features less o:max_dose_vaso (46): that column is the window's
//   vasopressor dose from which the bin is cut (the bin is 0 exactly when it is 0), so it would
//   hand the learner the answer. The fluids (o:input_4hourly, o:input_total) stay observed inputs,
//   as in the thesis. (The thesis's own 46 are Raghu et al.'s list, with Albumin, CO2, ionised
//   calcium and Elixhauser: the count matches, the columns do not.)
// * task full25 (AI Clinician's 5×5 grid): action = a:action (25 actions); observation = the 47
//   less o:max_dose_vaso and o:input_4hourly (45): input_4hourly is the window's fluid volume from
//   which the fluid bin is cut, the same leak for the fluid half of the action.
// * keep_dose_features = true keeps all 47 for either task (AI Clinician's state, leak included).
// * s′ is the next row's observation; the last row has no recorded successor, so its s′ = s.
// * The last row of a trajectory is terminal: r = −1 is death and r = +1 discharge alive, the two
//   absorbing states (the reward's sign says which; no bootstrapping past either). A last row with
//   r = 0 has no outcome: it is stored as truncated (learners bootstrap there), with a warning.
//
// The _RAW_ variant has the same columns with unnormalised values: binary features 0/1 instead of
// ±0.5, o:max_dose_vaso the dose in µg/kg/min instead of log(dose + 0.1), the rest in clinical
// units instead of z-scores (log-z-scores for the 11 log features). The reader treats both
// alike (batchirl's own normaliser standardises every dimension on the train split); it tells
// them apart by the binary columns (MimicSepsisCohort::variant) only to check the dose columns
// against the action bins.
//
// Errors (one line, "<file>: line L column C (<name>): <what> '<text>'"): a missing, extra or
// repeated column; a field that is empty (pandas writes NaN so), not a number, NaN or infinite,
// or out of float32 range; a non-integer traj, step or action; an action outside 0..24; a reward
// other than −1, 0, 1, or a nonzero reward before a trajectory's last row; a trajectory not
// starting at step 0, steps out of order or with a gap; the rows of one trajectory not
// contiguous (the pipeline writes them so; a file that is not would need sorting by traj, step,
// which the reader refuses to guess); no data rows. Warnings (the data is kept): trajectories
// longer than max_steps (20 four-hour windows), a trajectory spanning several m:icustayid, a last
// reward of 0, binary features fitting neither coding, dose columns that disagree with the action
// bins.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "batchirl/core/settings.h"
#include "batchirl/data/dataset.h"

namespace batchirl {

// The 47 observation columns of sepsis_cohort.py in file order (without the "o:" prefix):
// 4 binary, 32 z-scored, 11 log-z-scored.
// clang-format off
inline constexpr std::array<std::string_view, 47> kMimicSepsisFeatures = {
    // binary (the normalised file subtracts 0.5; max_dose_vaso becomes log(dose + 0.1))
    "gender", "mechvent", "max_dose_vaso", "re_admission",
    // z-scored
    "age", "Weight_kg", "GCS", "HR", "SysBP", "MeanBP", "DiaBP", "RR", "Temp_C", "FiO2_1",
    "Potassium", "Sodium", "Chloride", "Glucose", "Magnesium", "Calcium", "Hb", "WBC_count",
    "Platelets_count", "PTT", "PT", "Arterial_pH", "paO2", "paCO2", "Arterial_BE", "HCO3",
    "Arterial_lactate", "SOFA", "SIRS", "Shock_Index", "PaO2_FiO2", "cumulated_balance",
    // log-z-scored: zscore(log(0.1 + x))
    "SpO2", "BUN", "Creatinine", "SGOT", "SGPT", "Total_bili", "INR", "input_total",
    "input_4hourly", "output_total", "output_4hourly"};
// clang-format on
// The three meta columns (m: prefix).
inline constexpr std::array<std::string_view, 3> kMimicSepsisMeta = {"presumed_onset", "charttime",
                                                                     "icustayid"};
// The 54 column names in the order sepsis_cohort.py writes them.
std::vector<std::string> mimic_sepsis_columns();

enum class MimicSepsisTask {
  kVaso5,   // 5 vasopressor bins, the thesis's task
  kFull25,  // 5 fluid × 5 vasopressor bins
};
BATCHIRL_ENUM(MimicSepsisTask, {MimicSepsisTask::kVaso5, "vaso5"},
              {MimicSepsisTask::kFull25, "full25"})

struct MimicSepsisSettings {
  MimicSepsisTask task = MimicSepsisTask::kVaso5;
  // Keep o:max_dose_vaso (and for full25 o:input_4hourly) although they encode the action.
  bool keep_dose_features = false;
  // Trajectories longer than this (4-hour windows; the cohort has at most 20) are warned about.
  int max_steps = 20;
};
void validate(const MimicSepsisSettings& settings);
BATCHIRL_SETTINGS(MimicSepsisSettings, task, keep_dose_features, max_steps)

// The observation columns a task reads, in Dataset order (names without "o:").
std::vector<std::string> mimic_sepsis_feature_names(const MimicSepsisSettings& settings);
// 5 or 25.
int mimic_sepsis_num_actions(MimicSepsisTask task);

struct MimicSepsisCohort {
  Dataset dataset;                         // env_id "mimic-sepsis-vaso5" / "mimic-sepsis-full25"
  std::vector<std::string> feature_names;  // dataset.observations' columns
  std::vector<int64_t> traj_ids;           // per episode: its `traj` value
  std::vector<int64_t> icustay_ids;        // per episode: m:icustayid of its first row
  std::string variant;                     // "normalised", "raw" or "unknown" (see above)
  int died = 0, survived = 0, no_outcome = 0;  // trajectories by last reward −1 / +1 / 0
  std::vector<std::string> warnings;           // one line each, "<file>: ..."
};

// Reads and validates the file (see the header comment for the mapping and the checks).
MimicSepsisCohort read_mimic_sepsis(const std::filesystem::path& path,
                                    const MimicSepsisSettings& settings = {});

// True if a CSV header line is a mimic_sepsis one (it has a traj column and an o:, a: or r:
// column), so .csv files are routed to this reader and get its header errors.
bool is_mimic_sepsis_header(std::string_view header_line);
// The first line of a file (up to 1 MiB), "" if unreadable or empty.
std::string read_first_line(const std::filesystem::path& path);

}  // namespace batchirl
