// Subcommands of the pathlab binary that belong to the renderer: algorithms, render, scenes, bench.
#pragma once

#include <CLI/CLI.hpp>

namespace pathlab {
void add_renderer_commands(CLI::App& app);
void add_bench_command(CLI::App& app);
}  // namespace pathlab
