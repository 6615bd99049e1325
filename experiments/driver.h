// The experiment driver: renders every (scene, algorithm, spp or time budget, trial) of a config against
// its scene's reference, and writes runs.csv, summary.csv, costs.csv and manifest.json to the output
// folder. Every write is atomic and runs.csv is rewritten after each run, so a killed experiment loses
// at most the run in flight; rerunning the config skips the finished runs.
#pragma once

#include <filesystem>
#include <iosfwd>

#include "experiment_config.h"

namespace pathlab::experiments {

struct DriverOptions {
  std::filesystem::path out_dir;                        // default results/<name>
  std::filesystem::path cache_dir = "results/cache";
  bool fresh = false;                                   // ignore finished runs and start over
  std::int64_t max_runs = -1;                           // stop after this many new runs (for tests); -1: all
  std::ostream* log = nullptr;                          // plain progress lines when not on a terminal
};

struct DriverResult {
  std::size_t runs_total = 0, runs_done_now = 0, runs_reused = 0;
  std::filesystem::path out_dir;
  bool complete = false;
};

DriverResult run_experiment(const ExperimentConfig& config, const DriverOptions& options);

// The columns of runs.csv, summary.csv and costs.csv, each with its meaning (README "Experiment outputs").
const std::vector<std::pair<std::string, std::string>>& run_columns();

}  // namespace pathlab::experiments
