// `pathlab experiment CONFIG.json [--out DIR] [--fresh]`.
#include "commands.h"

#include <iostream>

#include "driver.h"
#include "progress.h"

namespace pathlab {

namespace {
struct ExperimentOptions {
  std::string config, out, cache = "results/cache";
  bool fresh = false;
  std::int64_t max_runs = -1;
};
}  // namespace

void add_experiment_commands(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* cmd = app.add_subcommand("experiment", "Run an experiment: spp sweeps against cached references, CSV out");
  cmd->add_option("config", o->config, "Experiment file (JSON)")->required();
  cmd->add_option("--out", o->out, "Output folder (default results/<experiment name>)");
  cmd->add_option("--cache", o->cache, "Reference cache folder (default results/cache)");
  cmd->add_flag("--fresh", o->fresh, "Start over instead of skipping the finished runs");
  cmd->add_option("--max-runs", o->max_runs, "Stop after this many new runs (resumable; for tests)");
  cmd->callback([o] {
    const auto config = experiments::load_experiment(o->config);
    experiments::DriverOptions opt;
    opt.out_dir = o->out;
    opt.cache_dir = o->cache;
    opt.fresh = o->fresh;
    opt.max_runs = o->max_runs;
    opt.log = &std::cerr;
    const auto r = experiments::run_experiment(config, opt);
    std::cout << "experiment " << config.name << ": " << r.runs_done_now << " runs rendered, " << r.runs_reused
              << " reused, " << (r.complete ? "complete" : "incomplete (rerun to continue)") << "; outputs in "
              << r.out_dir.string() << "/\n";
  });
}

}  // namespace pathlab
