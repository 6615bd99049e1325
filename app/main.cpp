// The pathlab binary: one executable, one subcommand per job (see README "Commands").
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.h"
#include "config.h"

int main(int argc, char** argv) {
  CLI::App app{"pathlab: a testbed for variance and convergence experiments in Monte Carlo path tracing"};
  app.require_subcommand(1);
  pathlab::add_catalog_commands(app);
  pathlab::add_render_command(app);
  pathlab::add_bench_command(app);
  pathlab::add_light_choice_command(app);
  pathlab::add_experiment_command(app);
  pathlab::add_merge_command(app);
  pathlab::add_slurm_command(app);
  pathlab::add_analysis_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::cerr << "pathlab: " << e.what() << " (see pathlab --help)\n";
    return 2;
  } catch (const pathlab::ConfigError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pathlab: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
