// `batchirl experiment FILE.toml` (an environments × sizes × methods × seeds grid, locally with
// --jobs N processes or over Open MPI under mpirun) and `batchirl report DIR` (summary.csv and
// Figure 4.5.1 from the cells' eval.json files).
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>

#include "batchirl/cli/commands.h"
#include "batchirl/core/error.h"
#include "batchirl/exp/cluster.h"
#include "batchirl/exp/experiment.h"
#include "batchirl/exp/report.h"
#include "batchirl/exp/reward_figure.h"

namespace batchirl::cli {
namespace {
namespace fs = std::filesystem;

struct ExperimentCliOptions {
  std::string file, out, data;
  int jobs = 1;
  bool quiet = false;
};

// A top-k mean, or n/a where no cell of the group defines it (k ≥ |A|).
std::string shown(const MeanSe& m) {
  return m.count > 0 ? fmt::format("{:.3f}", m.mean) : std::string("n/a");
}

void print_table(const std::vector<ReportRow>& rows) {
  // The method column is the series: method@variant where a grid has variants.
  fmt::print("{:<16} {:>6} {:<18} {:>5} {:>17} {:>19} {:>10} {:>7}\n", "env", "n", "method",
             "cells", "normalised ± se", "return ± se", "test top-1", "top-3");
  for (const ReportRow& r : rows) {
    if (r.normalized.count == 0 && r.mean_return.count == 0) {
      // A patient cell (no rollouts): the returns are n/a, the values are in table.md.
      fmt::print("{:<16} {:>6} {:<18} {:>5} {:>17} {:>19} {:>10} {:>7}\n", r.env, r.n, r.series(),
                 r.cells, "n/a", "n/a", shown(r.top1), shown(r.top3));
      continue;
    }
    fmt::print("{:<16} {:>6} {:<18} {:>5} {:>8.3f} ± {:<6.3f} {:>9.2f} ± {:<7.2f} {:>10} {:>7}\n",
               r.env, r.n, r.series(), r.cells, r.normalized.mean, r.normalized.se,
               r.mean_return.mean, r.mean_return.se, shown(r.top1), shown(r.top3));
  }
}

void print_report(const ReportResult& r) {
  print_table(r.rows);
  fmt::print("summary: {}\n", r.csv.string());
  const fs::path table = r.csv.parent_path() / "table.md";
  if (fs::exists(table)) fmt::print("table 4.5.2: {}\n", table.string());
  if (!r.png.empty()) fmt::print("figure: {} and {}\n", r.png.string(), r.svg.string());
  if (!r.note.empty()) fmt::print(stderr, "batchirl: {}\n", r.note);
}

void run_experiment_command(const ExperimentCliOptions& opt) {
  // Parse and check everything before MPI or any work starts: a bad file fails on every rank alike.
  ExperimentConfig config = load_experiment(opt.file);
  if (!opt.data.empty()) {
    use_dataset(config, opt.data);
    // Its own default directory: the grid's cohort cells and the file's must not mix.
    const fs::path base =
        !config.out.empty() ? fs::path(config.out) : fs::path("runs") / fs::path(opt.file).stem();
    config.out = base.string() + "-" + fs::path(opt.data).stem().string();
  }
  std::unique_ptr<Cluster> cluster = make_cluster();
  ExperimentOptions options;
  options.out = opt.out;
  options.jobs = opt.jobs;
  options.quiet = opt.quiet;
  options.report = false;  // printed below, on rank 0 only
  ExperimentResult result;
  try {
    result = run_experiment(config, options, *cluster);
  } catch (const std::exception& e) {
    if (cluster->size() > 1) {
      // One rank's error would leave the others waiting at a barrier.
      std::fprintf(stderr, "batchirl: error (rank %d): %s\n", cluster->rank(), e.what());
      cluster->abort(2);
    }
    throw;
  }
  const int rank = cluster->rank(), size = cluster->size();
  cluster.reset();  // MPI_Finalize before the report starts gnuplot (no fork() inside MPI)
  if (rank != 0) return;
  fmt::print("{} cells: {} run{}, {} done before; {:.1f}s -> {}\n", result.cells, result.ran,
             size > 1 ? fmt::format(" by rank 0 of {}", size) : "", result.skipped, result.seconds,
             result.out.string());
  print_report(write_report(result.out));
}

}  // namespace

void add_experiment_commands(CLI::App& app) {
  auto opt = std::make_shared<ExperimentCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "experiment", "Run an experiment grid (envs x sizes x methods x seeds); resumable");
  cmd->add_option("file", opt->file, "experiment TOML (see experiments/)")->required();
  cmd->add_option("--out", opt->out, "output directory (default: the file's out, else runs/STEM)");
  cmd->add_option("--jobs", opt->jobs, "cells in parallel (local processes)")
      ->capture_default_str()
      ->check(kPositive);
  cmd->add_option("--data", opt->data,
                  "a prepared dataset (e.g. a mimic_sepsis cohort) instead of the grid's envs and "
                  "sizes: each trial splits it by patient (needs [irl] test_fraction > 0); "
                  "default --out: the file's out, then -STEM of the dataset");
  cmd->add_flag("--quiet", opt->quiet, "no progress line");
  cmd->callback([opt] { run_experiment_command(*opt); });

  auto dir = std::make_shared<std::string>();
  CLI::App* report = app.add_subcommand(
      "report", "Aggregate a grid's eval.json files: summary.csv and Figure 4.5.1 (PNG, SVG)");
  report->add_option("dir", *dir, "grid output directory")->required();
  report->callback([dir] { print_report(write_report(*dir)); });

  auto fig = std::make_shared<RewardFigureOptions>();
  auto fig_out = std::make_shared<std::string>(), fig_run = std::make_shared<std::string>();
  CLI::App* figure = app.add_subcommand(
      "reward-figure",
      "Figure 4.5.2: a run's learned reward vs standardised vitals, no vasopressor vs vasopressor "
      "(figure.csv, PNG, SVG)");
  figure->add_option("--run", *fig_run, "run directory of a reward-learning method")->required();
  figure->add_option("--out", *fig_out, "output directory")->required();
  figure->add_option("--data", fig->data,
                     "dataset whose states are plotted (default: the one the run learned from)");
  figure->callback([fig, fig_out, fig_run] {
    fig->run_dir = *fig_run;
    fig->out = *fig_out;
    const nlohmann::json r = write_reward_figure(*fig);
    fmt::print("{} points -> {}\n", r["points"].get<int>(), (fig->out / "figure.csv").string());
    if (r.contains("png")) {
      fmt::print("figure: {} and {}\n", (fig->out / "figure.png").string(),
                 (fig->out / "figure.svg").string());
    }
    if (r.contains("note")) fmt::print(stderr, "batchirl: {}\n", r["note"].get<std::string>());
  });
}

}  // namespace batchirl::cli
