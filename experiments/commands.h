// Subcommands of the pathlab binary that belong to the experiment driver.
#pragma once

#include <CLI/CLI.hpp>

namespace pathlab {
void add_experiment_commands(CLI::App& app);
}  // namespace pathlab
