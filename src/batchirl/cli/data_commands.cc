#include "batchirl/cli/commands.h"

namespace batchirl::cli {

void add_data_commands(CLI::App& app) { app.add_subcommand("data", "Demonstration datasets"); }

}  // namespace batchirl::cli
