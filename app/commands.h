// The subcommands of the pathlab binary, one file each under app/ (README "Commands").
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace pathlab {
void add_catalog_commands(CLI::App& app);      // algorithms, samplers, scenes, columns
void add_render_command(CLI::App& app);        // render
void add_bench_command(CLI::App& app);         // bench
void add_light_choice_command(CLI::App& app);  // light-choice
void add_experiment_command(CLI::App& app);    // experiment
void add_merge_command(CLI::App& app);         // merge
void add_slurm_command(CLI::App& app);         // slurm
void add_analysis_commands(CLI::App& app);     // plot, check, report

// Runs `python3 -m analysis.MODULE ARGS` (plot, check, report, ...) in a child process; returns its exit status.
int run_analysis(const std::string& module, const std::vector<std::string>& args);
}  // namespace pathlab
