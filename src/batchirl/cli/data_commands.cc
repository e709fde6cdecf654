// batchirl data info FILE [--json] | batchirl data convert IN OUT [--subsample K
// [--subsample-offset O]]: thin wrappers over data/io.h, data/mimic_sepsis_io.h and data/summary.h.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "batchirl/cli/commands.h"
#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/data/mimic_sepsis_io.h"
#include "batchirl/data/summary.h"

namespace batchirl::cli {
namespace {

// The reading flags info and convert share.
struct ReadArgs {
  std::string format;  // "" = detect
  std::string task;    // "" = vaso5 (mimic-sepsis only)
  bool keep_dose_features = false;
};

void add_read_options(CLI::App* cmd, ReadArgs& args) {
  cmd->add_option("--format", args.format,
                  "Input format: d4rl, minari, csv or mimic-sepsis (default: from the path; a "
                  ".csv whose header has traj and o:/a:/r: columns is mimic-sepsis)");
  cmd->add_option("--task", args.task,
                  "mimic-sepsis only: vaso5 (5 vasopressor bins, 46 features; default) or full25 "
                  "(5x5 fluid x vasopressor bins, 45 features)");
  cmd->add_flag("--keep-dose-features", args.keep_dose_features,
                "mimic-sepsis only: keep o:max_dose_vaso (and for full25 o:input_4hourly), the "
                "columns the action bins are cut from");
}

struct Loaded {
  DatasetFormat format;
  Dataset dataset;
  std::optional<MimicSepsisCohort> cohort;  // mimic-sepsis: the cohort's extra facts
};

Loaded load(const std::string& path, const ReadArgs& args) {
  const DatasetFormat format =
      args.format.empty() ? detect_format_for_reading(path) : parse_format(args.format);
  if (format != DatasetFormat::kMimicSepsis) {
    require(args.task.empty() && !args.keep_dose_features,
            "{}: --task and --keep-dose-features apply to mimic-sepsis cohorts, this is {}", path,
            format_name(format));
    return {format, load_dataset(path, {.format = format}), std::nullopt};
  }
  MimicSepsisSettings settings;
  if (!args.task.empty()) settings.task = parse_enum<MimicSepsisTask>(args.task, "--task");
  settings.keep_dose_features = args.keep_dose_features;
  MimicSepsisCohort cohort = read_mimic_sepsis(path, settings);
  for (const std::string& w : cohort.warnings)
    std::fprintf(stderr, "batchirl: warning: %s\n", w.c_str());
  Dataset ds = std::move(cohort.dataset);
  cohort.dataset = Dataset{};
  return {format, std::move(ds), std::move(cohort)};
}

}  // namespace

void add_data_commands(CLI::App& app) {
  CLI::App* data =
      app.add_subcommand("data", "Demonstration datasets (D4RL, Minari, CSV; mimic_sepsis in)");
  data->require_subcommand(1);

  struct InfoArgs {
    std::string path;
    bool json = false;
    ReadArgs read;
  };
  auto info_args = std::make_shared<InfoArgs>();
  CLI::App* info = data->add_subcommand("info", "Print a dataset's summary");
  info->add_option("FILE", info_args->path,
                   "Dataset: .hdf5/.h5 (D4RL or Minari), .csv (batchirl or mimic_sepsis), or a "
                   "Minari directory")
      ->required();
  info->add_flag("--json", info_args->json, "Print one JSON object instead of text");
  add_read_options(info, info_args->read);
  info->callback([info_args] {
    const Loaded in = load(info_args->path, info_args->read);
    const DatasetSummary s = summarize(in.dataset);
    if (info_args->json) {
      nlohmann::ordered_json j = to_json(s);
      j["path"] = info_args->path;
      j["format"] = format_name(in.format);
      if (in.cohort) {
        const MimicSepsisCohort& c = *in.cohort;
        j["mimic_sepsis"] = {
            {"variant", c.variant},   {"features", c.feature_names}, {"died", c.died},
            {"survived", c.survived}, {"no_outcome", c.no_outcome},  {"warnings", c.warnings}};
      }
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf("path:          %s (%s)\n%s", info_args->path.c_str(), format_name(in.format),
                  to_text(s).c_str());
      if (in.cohort) {
        const MimicSepsisCohort& c = *in.cohort;
        std::printf(
            "cohort:        %s file; %d died (r = -1), %d survived (r = +1), %d no outcome\n",
            c.variant.c_str(), c.died, c.survived, c.no_outcome);
        std::string names;
        for (const std::string& f : c.feature_names) names += (names.empty() ? "" : " ") + f;
        std::printf("features:      %s\n", names.c_str());
      }
    }
  });

  struct ConvertArgs {
    std::string in, out;
    ReadArgs read;
    int subsample = 1, subsample_offset = 0;
    bool no_next_obs = false;
  };
  auto convert_args = std::make_shared<ConvertArgs>();
  CLI::App* convert = data->add_subcommand(
      "convert",
      "Convert between formats (by extension: .hdf5/.h5 = D4RL, .csv, no extension = "
      "Minari directory; a mimic_sepsis cohort converts to any of them); the output is written "
      "atomically");
  convert->add_option("IN", convert_args->in, "Input dataset")->required();
  convert->add_option("OUT", convert_args->out, "Output path")->required();
  add_read_options(convert, convert_args->read);
  convert->add_option("--subsample", convert_args->subsample,
                      "keep the transitions at positions 0, K, 2K, ... of each episode, each "
                      "with its own time step (default 1: all)");
  convert->add_option("--subsample-offset", convert_args->subsample_offset,
                      "with --subsample K: keep positions O, O + K, O + 2K, ... instead (0 <= O < "
                      "K)");
  convert->add_flag("--no-next-obs", convert_args->no_next_obs,
                    "drop the next observations: an (s, a)-only dataset (not for Minari)");
  convert->callback([convert_args] {
    require(convert_args->subsample >= 1, "data convert: --subsample must be >= 1, got {}",
            convert_args->subsample);
    require(convert_args->subsample_offset >= 0 &&
                convert_args->subsample_offset < convert_args->subsample,
            "data convert: --subsample-offset must be in [0, --subsample = {}), got {}",
            convert_args->subsample, convert_args->subsample_offset);
    Loaded in = load(convert_args->in, convert_args->read);
    if (convert_args->subsample > 1)
      in.dataset =
          subsample_episodes(in.dataset, convert_args->subsample, convert_args->subsample_offset);
    if (convert_args->no_next_obs) in.dataset = without_next_observations(std::move(in.dataset));
    save_dataset(convert_args->out, in.dataset);
    std::printf("wrote %s (%s): %d episodes, %lld transitions\n", convert_args->out.c_str(),
                format_name(detect_format_for_writing(convert_args->out)),
                in.dataset.num_episodes(), static_cast<long long>(in.dataset.num_transitions()));
  });
}

}  // namespace batchirl::cli
