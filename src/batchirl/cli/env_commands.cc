#include "batchirl/cli/commands.h"

namespace batchirl::cli {

void add_env_commands(CLI::App& app) { app.add_subcommand("env", "Environments (Gymnasium-exact)"); }

}  // namespace batchirl::cli
