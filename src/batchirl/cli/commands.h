// Each subcommand family registers itself on the root app; each lives in its own file and is a
// thin layer over the library.
#pragma once

#include <CLI/CLI.hpp>

namespace batchirl::cli {

void add_env_commands(CLI::App& app);     // env verify | env rollout | env list
void add_data_commands(CLI::App& app);    // data info | data convert
void add_demo_command(CLI::App& app);     // demo (the README's main job)
void add_expert_commands(CLI::App& app);  // expert train | expert eval (Double DQN experts)
void add_demos_command(CLI::App& app);    // demos (expert demonstrations of several sizes)
void add_irl_commands(CLI::App& app);     // irl | eval
void add_experiment_commands(CLI::App& app);  // experiment | report (grids, Figure 4.5.1)
void add_transfer_command(CLI::App& app);     // transfer (online DQN on a learned reward)

}  // namespace batchirl::cli
