// `batchirl reward-figure` (thesis Figure 4.5.2): a run's learned reward r(s, a) = wᵀφ(s, a)
// against standardised vitals, for no vasopressor versus vasopressor on, over the states of a
// dataset (by default the one the run learned from).
//
// What is plotted. For each vital v (Sepsis-Sim-v2: heart rate, systolic BP, glucose; a MIMIC-III
// cohort: platelets, mean BP, heart rate) the dataset's transitions are grouped by z = (x − mean)
// / std of v over the dataset: a vital with at most 10 distinct values (the simulator's levels)
// gets one group per value, any other 0.5-wide bins of z over [−3, 3] (values outside go to the end
// bins). Each group's point is the mean over its states s of the mean of r(s, a) over the actions
// a of the arm: on Sepsis-Sim-v2 "no vasopressor" = the 4 actions with the vasopressor bit off,
// "vasopressor" = the 4 with it on; on a MIMIC cohort "no vasopressor" = vasopressor bin 0,
// "vasopressor (high dose)" = bin 4 (the thesis's arms; for full25 every fluid bin of that
// vasopressor bin). The other vitals stay as the patients had them, so each curve is the reward's
// dependence on v along the cohort, not a partial derivative.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace batchirl {

struct RewardFigureOptions {
  std::filesystem::path run_dir;
  std::filesystem::path out;  // directory: figure.csv, figure.gp, figure.png, figure.svg
  std::string data;           // "" = the run's dataset (result.json's data)
};

struct RewardFigurePoint {
  std::string vital;
  int column = 0;      // observation column
  double z = 0;        // group centre in standardised units (the value's z for a level)
  double value = 0;    // mean raw value of the vital in the group
  std::string arm;     // "no vasopressor", "vasopressor" / "vasopressor (high dose)"
  double reward = 0;   // mean over the group's states of the arm's mean r(s, a)
  int64_t states = 0;  // transitions in the group
  // Share of the group's transitions whose recorded action is one of the arm's: what the
  // clinicians did there, to read the reward against.
  double recorded_share = 0;
};

// The numbers of the figure (Error: a run without a reward, a dataset whose env is neither
// Sepsis-Sim-v2 nor a mimic-sepsis cohort, a vital without spread).
std::vector<RewardFigurePoint> reward_figure_points(const RewardFigureOptions& options);
std::string reward_figure_csv(const std::vector<RewardFigurePoint>& points);

// Writes out/figure.csv and, with gnuplot on PATH, out/figure.{gp,png,svg}; returns a summary
// (points, paths relative to out, the run's method and env).
nlohmann::json write_reward_figure(const RewardFigureOptions& options);

}  // namespace batchirl
