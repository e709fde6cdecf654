// batchirl data info FILE [--json] | batchirl data convert IN OUT: thin wrappers over
// data/io.h and data/summary.h.
#include <cstdio>
#include <memory>
#include <string>

#include "batchirl/cli/commands.h"
#include "batchirl/data/io.h"
#include "batchirl/data/summary.h"

namespace batchirl::cli {

void add_data_commands(CLI::App& app) {
  CLI::App* data = app.add_subcommand("data", "Demonstration datasets (D4RL, Minari, CSV)");
  data->require_subcommand(1);

  struct InfoArgs {
    std::string path;
    bool json = false;
  };
  auto info_args = std::make_shared<InfoArgs>();
  CLI::App* info = data->add_subcommand("info", "Print a dataset's summary");
  info->add_option("FILE", info_args->path,
                   "Dataset: .hdf5/.h5 (D4RL or Minari), .csv, or a Minari directory")
      ->required();
  info->add_flag("--json", info_args->json, "Print one JSON object instead of text");
  info->callback([info_args] {
    const Dataset ds = load_dataset(info_args->path);
    const DatasetSummary s = summarize(ds);
    if (info_args->json) {
      nlohmann::ordered_json j = to_json(s);
      j["path"] = info_args->path;
      j["format"] = format_name(detect_format_for_reading(info_args->path));
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf("path:          %s (%s)\n%s", info_args->path.c_str(),
                  format_name(detect_format_for_reading(info_args->path)), to_text(s).c_str());
    }
  });

  struct ConvertArgs {
    std::string in, out;
  };
  auto convert_args = std::make_shared<ConvertArgs>();
  CLI::App* convert = data->add_subcommand(
      "convert",
      "Convert between formats (by extension: .hdf5/.h5 = D4RL, .csv, no extension = "
      "Minari directory); the output is written atomically");
  convert->add_option("IN", convert_args->in, "Input dataset")->required();
  convert->add_option("OUT", convert_args->out, "Output path")->required();
  convert->callback([convert_args] {
    const Dataset ds = load_dataset(convert_args->in);
    save_dataset(convert_args->out, ds);
    std::printf("wrote %s (%s): %d episodes, %lld transitions\n", convert_args->out.c_str(),
                format_name(detect_format_for_writing(convert_args->out)), ds.num_episodes(),
                static_cast<long long>(ds.num_transitions()));
  });
}

}  // namespace batchirl::cli
