// `pathlab experiment CONFIG.json [--out DIR] [--fresh]`.
#include "commands.h"

#include <unistd.h>

#include <iostream>

#include "driver.h"
#include "progress.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace pathlab {

namespace {
struct ExperimentOptions {
  std::string config, out, cache = "results/cache";
  bool fresh = false;
  std::int64_t max_runs = -1;
};
}  // namespace

namespace {
// plot and check are Python programs under analysis/ that read only the result files; the binary hands
// over to Debian's interpreter (which has numpy and matplotlib), keeping one command-line interface.
[[noreturn]] void exec_analysis(const std::string& script, const std::string& dir) {
  const std::string path = std::string(PATHLAB_ANALYSIS_DIR) + "/" + script;
  const char* python = "/usr/bin/python3";
  execl(python, python, path.c_str(), dir.c_str(), static_cast<char*>(nullptr));
  throw std::runtime_error(std::string("cannot run ") + python + " " + path + ": " + std::strerror(errno));
}
}  // namespace

void add_experiment_commands(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* plot = app.add_subcommand("plot", "Regenerate an experiment's plots and cost tables from its CSV files (DIR/plots/)");
  plot->add_option("dir", *dir, "Experiment output folder")->required();
  plot->callback([dir] { exec_analysis("plot.py", *dir); });
  auto* check = app.add_subcommand("check", "Regression check that MIS beats plain sampling; exit 0 when all criteria hold");
  check->add_option("dir", *dir, "Experiment output folder")->required();
  check->callback([dir] { exec_analysis("check.py", *dir); });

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
