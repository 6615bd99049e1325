// Subcommands of the pathlab binary that belong to the renderer: algorithms, render, scenes.
#pragma once

#include <CLI/CLI.hpp>

namespace pathlab {
void add_renderer_commands(CLI::App& app);
}  // namespace pathlab
