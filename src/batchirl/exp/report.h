// `batchirl report`: aggregates the eval.json of every cell under a grid's output directory into
// summary.csv and summary.md (mean and standard error over seeds per env × size × method ×
// variant, what the IRL loop did, reward transfer) and draws thesis
// Figure 4.5.1 with gnuplot: normalised return vs demonstration episodes (log x), one panel per
// environment, one line per method, error bars of one standard error.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace batchirl {

struct MeanSe {
  double mean = 0;
  double se = 0;  // sample standard deviation (n − 1) / √n; 0 for a single value
  int count = 0;  // values that entered (non-null ones); 0: mean and se are NaN
};
MeanSe mean_se(const std::vector<double>& values);

struct ReportRow {
  std::string env;
  int n = 0;
  std::string method;
  std::string variant;  // "" for cells of a grid without variants
  int cells = 0;
  int method_rank = 0;  // the (method, variant) series' place in the grid's order (legend order)
  MeanSe normalized, mean_return, top1, top3;
  // The IRL loop, from each cell's eval.json "irl": stop_reason → cells (every cell with one,
  // "n/a" for methods without a loop). The iterations and π0 counts are over loop cells only
  // (stop_reason ≠ n/a): returned_pi0 counts those that returned π0 (chosen == 0 or iterations
  // == 0; chosen −1, a mixture, is not π0).
  std::map<std::string, int> stop_reasons;
  int loop_cells = 0;
  MeanSe iterations;
  int returned_pi0 = 0;
  // bc and tril cells with a training record (eval.json irl.bc / irl.tril): how many there are,
  // and how many returned the untrained network (no validation evaluation, or k-fold's mean, beat
  // the initialisation), a fallback the report names.
  int bc_cells = 0, bc_untrained = 0;
  // Cells whose run selected its checkpoint online (result.json "online_selection", NOT batch):
  // how many, and the mean of their selected_return, the best 10-episode return the selection
  // saw (the number IQ-Learn's reference logs as its result), beside the group's held-out return.
  int online_cells = 0;
  MeanSe online_selected_return;
  // Reward transfer's normalised return per reward kind (eval.json "transfer"); cells without
  // transfer, or with a null value, are left out of that kind's mean.
  std::map<std::string, MeanSe> transfer_normalized;
  // [ope] grids: each estimator's estimate and its |estimate − truth| (eval.json "ope").
  std::map<std::string, MeanSe> ope, ope_abs_error;
  // Value error (thesis Definition 2): |discounted true return of the expert − of the policy|.
  MeanSe value_error;
  // Patient cells (a clinician cohort or a prepared dataset, exp/experiment.h run_cell): test
  // patients per cell (mean), and on Sepsis-Sim-v2 the exact values of eval.json "sepsis", by
  // key (sepsis_value_keys()); empty for other cells.
  MeanSe test_patients;
  std::map<std::string, MeanSe> sepsis;
  // HypercubeNav cells (Table 5.4.1): eval.json time_to_goal.normalized, the policy's mean steps
  // to the goal over the expert's on the same starts; empty for other cells.
  MeanSe time_to_goal;
  MeanSe reached_goal;  // time_to_goal.reached_fraction: the share of episodes that reach it

  // "method" or "method@variant": the figure's line and the tables' label.
  std::string series() const { return variant.empty() ? method : method + "@" + variant; }
};

// The eval.json "sepsis" keys the report aggregates, in column order: the policy's true value,
// the transfer value of its reward and of a random w (γ 0.99, then γ 1, each), the transfer
// policy's P(death) and P(discharge) within 20 steps, then the clinician's, the optimum's and the
// uniform random policy's values.
const std::vector<std::string>& sepsis_value_keys();

// Every eval.json below dir (cell directories only; temporary ones are skipped), grouped and
// ordered by env, size, method, variant — in the grid's order when dir holds experiment.json,
// else sorted.
std::vector<ReportRow> aggregate_runs(const std::filesystem::path& dir);

// env,n,method,cells,normalized_mean,normalized_se,return_mean,return_se,test_top1_mean,test_top1_se,
// test_top3_mean,test_top3_se,variant,stop_reasons,mean_iterations,returned_pi0 and, for each
// transfer reward kind any row has (learned, random, zero, in that order),
// transfer_<kind>_normalized_mean,transfer_<kind>_normalized_se, then value_error_mean,
// value_error_se, then — only when some row has patient cells — test_patients_mean and
// sepsis_<key>_mean,sepsis_<key>_se for each of sepsis_value_keys() — numbers in shortest
// round-trip form, so two equal grids give equal files. Each mean and se is over the group's
// cells that have a value (eval.json non-null: top-k with k ≥ |A| is null); a group where no cell
// has one gets two empty fields (a missing value to CSV readers: pandas NaN, R NA), never "nan"
// or a made-up number. stop_reasons is "reason:count;..." sorted by reason (e.g.
// "margin:3;max_iterations:2"); mean_iterations and returned_pi0 are empty for a group without
// loop cells. The columns after top3_se were added later, at the end, so that positional readers
// of the older file keep working.
std::string summary_csv(const std::vector<ReportRow>& rows);

// The same as a Markdown table for reading (mean ± se to 3 decimals, n/a where undefined;
// returned π0 as k/loop cells; a variant column only if some row has a variant; true value,
// transfer value and random-w transfer at γ 0.99 only if some row has Sepsis-Sim-v2 values).
std::string summary_markdown(const std::vector<ReportRow>& rows, const std::string& title);

// Table 4.5.2 (thesis §4.5.3) from the patient rows: per method, top-1 and top-3 action match on
// the test patients as mean ± sample standard deviation over the trials (in %), and on
// Sepsis-Sim-v2 the true value, the transfer value and the random-w control (γ 0.99 / γ 1), with
// the clinician's and the optimal policy's values and the thesis's MIMIC numbers beside. "" when
// no row has patient cells.
std::string table_4_5_2_markdown(const std::vector<ReportRow>& rows);
// Thesis Table 5.4.1 from the HypercubeNav rows: normalised time to goal per env and method,
// beside the thesis's numbers; "" when there are none.
std::string table_5_4_1_markdown(const std::vector<ReportRow>& rows);

// gnuplot's single-quoted string for s (a quote is doubled).
std::string gnuplot_quote(const std::string& s);
// The script lines that draw `body` (plot commands, data defined before) once into png and once
// into svg, both width × height, in the project's font.
std::string gnuplot_png_and_svg(const std::string& body, int width, int height,
                                const std::filesystem::path& png, const std::filesystem::path& svg);

// The gnuplot script that draws the rows into png_path and svg_path (data inline): one panel per
// env with every series, or, past 8 series (a grid of variants), one panel per (env, method) with
// that method's variants, up to 4 panels a row.
std::string figure_script(const std::vector<ReportRow>& rows, const std::filesystem::path& png_path,
                          const std::filesystem::path& svg_path, const std::string& title);

struct ReportResult {
  std::vector<ReportRow> rows;
  std::filesystem::path csv, md, png, svg;  // png/svg empty when no figure was drawn
  std::string note;                         // why no figure, if none
};

bool gnuplot_on_path();
struct GnuplotOutputs {
  std::filesystem::path png, svg;
  std::string note;  // gnuplot's first output line, if it printed any
};
// Draws dir/<stem>.png and dir/<stem>.svg with gnuplot: script(png, svg) returns a script writing
// those two files. dir/<stem>.gp keeps it with the final names beside it (no machine paths); the
// run writes temporary names that are renamed once gnuplot succeeded. Error if it fails.
GnuplotOutputs draw_with_gnuplot(
    const std::filesystem::path& dir, const std::string& stem,
    const std::function<std::string(const std::filesystem::path&, const std::filesystem::path&)>&
        script);

// Writes dir/summary.csv, dir/summary.md, dir/table.md when some cell is a patient cell, and, if
// gnuplot is on PATH, dir/figure.{gp,png,svg} (all atomically). Throws Error if dir holds no
// eval.json or gnuplot fails.
ReportResult write_report(const std::filesystem::path& dir);

}  // namespace batchirl
