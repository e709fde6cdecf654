#include "batchirl/cli/commands.h"

namespace batchirl::cli {

void add_demo_command(CLI::App& app) { app.add_subcommand("demo", "Run the built-in default job"); }

}  // namespace batchirl::cli
