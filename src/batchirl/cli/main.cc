// batchirl command line: parses, dispatches, and turns every batchirl::Error into a one-line
// message and exit code 2.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "batchirl/cli/commands.h"
#include "batchirl/core/allocator.h"
#include "batchirl/core/error.h"

int main(int argc, char** argv) {
  batchirl::keep_freed_memory();  // training's freed matrices stay in the process
                                  // (core/allocator.h)
  CLI::App app{"batchirl: batch inverse reinforcement learning and imitation learning"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "batchirl 0.1.0");
  batchirl::cli::add_env_commands(app);
  batchirl::cli::add_data_commands(app);
  batchirl::cli::add_demo_command(app);
  batchirl::cli::add_expert_commands(app);
  batchirl::cli::add_demos_command(app);
  batchirl::cli::add_irl_commands(app);
  batchirl::cli::add_experiment_commands(app);
  batchirl::cli::add_transfer_command(app);
  batchirl::cli::add_ope_command(app);
  batchirl::cli::add_gmmil_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11's own errors in batchirl's one-line form (its text may span lines).
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n') c = ' ';
    while (!what.empty() && what.back() == ' ') what.pop_back();
    std::fprintf(stderr, "batchirl: error: command line: %s (see --help)\n", what.c_str());
    return 2;
  } catch (const batchirl::Error& e) {
    std::fprintf(stderr, "batchirl: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "batchirl: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
