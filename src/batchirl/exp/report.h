// `batchirl report`: aggregates the eval.json of every cell under a grid's output directory into
// summary.csv (mean and standard error over seeds per env × size × method) and draws thesis
// Figure 4.5.1 with gnuplot: normalised return vs demonstration episodes (log x), one panel per
// environment, one line per method, error bars of one standard error.
#pragma once

#include <filesystem>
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
  int cells = 0;
  int method_rank = 0;  // the method's place in the grid's order (legend order)
  MeanSe normalized, mean_return, top1, top3;
};

// Every eval.json below dir (cell directories only; temporary ones are skipped), grouped and
// ordered by env, size, method — in the grid's order when dir holds experiment.json, else sorted.
std::vector<ReportRow> aggregate_runs(const std::filesystem::path& dir);

// env,n,method,cells,normalized_mean,normalized_se,return_mean,return_se,top1_mean,top1_se,
// top3_mean,top3_se — numbers in shortest round-trip form, so two equal grids give equal files.
// Each mean and se is over the group's cells that have a value (eval.json non-null: top-k with
// k ≥ |A| is null); a group where no cell has one gets two empty fields (a missing value to CSV
// readers: pandas NaN, R NA), never "nan" or a made-up number.
std::string summary_csv(const std::vector<ReportRow>& rows);

// The gnuplot script that draws the rows into png_path and svg_path (data inline).
std::string figure_script(const std::vector<ReportRow>& rows, const std::filesystem::path& png_path,
                          const std::filesystem::path& svg_path, const std::string& title);

struct ReportResult {
  std::vector<ReportRow> rows;
  std::filesystem::path csv, png, svg;  // png/svg empty when no figure was drawn
  std::string note;                     // why no figure, if none
};

// Writes dir/summary.csv and, if gnuplot is on PATH, dir/figure.{gp,png,svg} (all atomically).
// Throws Error if dir holds no eval.json or gnuplot fails.
ReportResult write_report(const std::filesystem::path& dir);

}  // namespace batchirl
